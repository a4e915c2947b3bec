/* SPDX-License-Identifier: GPL-2.0 */
/*
 * What the project's emulated SPI chips share: a virtual SPI controller with one chip select whose
 * device is bound to spidev (so user space talks to the emulation through /dev/spidevB.0 exactly as
 * to a real chip), and the module's one platform device that probes it.
 */
#ifndef SPI_SIM_CHIP_H
#define SPI_SIM_CHIP_H

#include <linux/err.h>
#include <linux/platform_device.h>
#include <linux/slab.h>
#include <linux/spi/spi.h>
#include <linux/string.h>

struct spi_sim_chip_desc {
	const char *modalias;     /* spidev's name for the chip, e.g. "adis16448-sim" */
	u32 controller_max_hz;    /* the controller's (and so the chip's) SPI clock limit */
	u32 device_max_hz;        /* the device's default clock */
	int (*transfer_one_message)(struct spi_controller *ctlr, struct spi_message *msg);
};

/* Registers ctlr (mode 3, 8-bit words, one chip select) and adds its device for spidev. */
static inline int spi_sim_register_chip(struct device *dev, struct spi_controller *ctlr,
					const struct spi_sim_chip_desc *d)
{
	struct spi_device *spi;
	int ret;

	ctlr->bus_num = -1;
	ctlr->num_chipselect = 1;
	ctlr->mode_bits = SPI_CPOL | SPI_CPHA;
	ctlr->bits_per_word_mask = SPI_BPW_MASK(8);
	ctlr->max_speed_hz = d->controller_max_hz;
	ctlr->transfer_one_message = d->transfer_one_message;
	ret = devm_spi_register_controller(dev, ctlr);
	if (ret)
		return ret;

	spi = spi_alloc_device(ctlr);
	if (!spi)
		return -ENOMEM;
	spi->chip_select = 0;
	spi->max_speed_hz = d->device_max_hz;
	spi->mode = SPI_MODE_3;
	spi->bits_per_word = 8;
	strscpy(spi->modalias, d->modalias, sizeof(spi->modalias));
	/* Bind spidev to this chip select; the SPI core frees driver_override with the device. */
	spi->driver_override = kstrdup("spidev", GFP_KERNEL);
	ret = spi_add_device(spi);
	if (ret)
		spi_dev_put(spi);
	return ret;
}

/* Module init/exit: the platform driver and the single device named like it. */
static inline int spi_sim_module_init(struct platform_driver *drv, struct platform_device **pdev)
{
	int ret = platform_driver_register(drv);

	if (ret)
		return ret;
	*pdev = platform_device_register_simple(drv->driver.name, -1, NULL, 0);
	if (IS_ERR(*pdev)) {
		platform_driver_unregister(drv);
		return PTR_ERR(*pdev);
	}
	return 0;
}

static inline void spi_sim_module_exit(struct platform_driver *drv, struct platform_device *pdev)
{
	platform_device_unregister(pdev);
	platform_driver_unregister(drv);
}

#endif /* SPI_SIM_CHIP_H */
