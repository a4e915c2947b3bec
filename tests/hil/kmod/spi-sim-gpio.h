/* SPDX-License-Identifier: GPL-2.0 */
/*
 * What the project's emulated SPI chips share for their interrupt pins (ADIS16448 DIO1/DIO2,
 * ICM-42688-P INT1): a GPIO chip of input lines whose levels the emulation drives, with its own
 * interrupt domain (edge types only), so a user-space data-ready reader goes through the real
 * gpiolib character device: gpiolib-cdev's hard handler stamps the edge (CLOCK_MONOTONIC) as it
 * does for a SoC GPIO. Debian's kernel has no gpio-sim (CONFIG_GPIO_SIM off).
 *
 * An edge the line's requested interrupt type asks for calls the domain's handler at once
 * (generic_handle_domain_irq_safe: from the chip's hrtimer in hard interrupt context or from an
 * SPI message in process context alike). Edges raised while the previous one's interrupt thread
 * has not run yet merge into one event, as on a SoC GPIO whose controller latches one pending edge.
 */
#ifndef SPI_SIM_GPIO_H
#define SPI_SIM_GPIO_H

#include <linux/gpio/driver.h>
#include <linux/irq.h>
#include <linux/irqdomain.h>

#define SPI_SIM_GPIO_MAX_LINES 2

struct spi_sim_gpio {
	struct gpio_chip gc;
	int level[SPI_SIM_GPIO_MAX_LINES];
	unsigned int irq_type[SPI_SIM_GPIO_MAX_LINES];
	bool irq_enabled[SPI_SIM_GPIO_MAX_LINES];
};

/* Drives a line; returns true when the change raised the line's interrupt. */
static inline bool spi_sim_gpio_set(struct spi_sim_gpio *g, unsigned int line, int level)
{
	unsigned int type;

	level = !!level;
	if (line >= g->gc.ngpio || g->level[line] == level)
		return false;
	WRITE_ONCE(g->level[line], level);
	type = READ_ONCE(g->irq_type[line]);
	if (!READ_ONCE(g->irq_enabled[line]))
		return false;
	if ((level && (type & IRQ_TYPE_EDGE_RISING)) || (!level && (type & IRQ_TYPE_EDGE_FALLING))) {
		generic_handle_domain_irq_safe(g->gc.irq.domain, line);
		return true;
	}
	return false;
}

static int spi_sim_gpio_get_direction(struct gpio_chip *gc, unsigned int offset)
{
	return GPIO_LINE_DIRECTION_IN;
}

static int spi_sim_gpio_direction_input(struct gpio_chip *gc, unsigned int offset)
{
	return 0;
}

static int spi_sim_gpio_get(struct gpio_chip *gc, unsigned int offset)
{
	struct spi_sim_gpio *g = gpiochip_get_data(gc);

	return READ_ONCE(g->level[offset]);
}

static void spi_sim_gpio_irq_mask(struct irq_data *d)
{
	struct gpio_chip *gc = irq_data_get_irq_chip_data(d);
	struct spi_sim_gpio *g = gpiochip_get_data(gc);
	irq_hw_number_t hw = irqd_to_hwirq(d);

	WRITE_ONCE(g->irq_enabled[hw], false);
	gpiochip_disable_irq(gc, hw);
}

static void spi_sim_gpio_irq_unmask(struct irq_data *d)
{
	struct gpio_chip *gc = irq_data_get_irq_chip_data(d);
	struct spi_sim_gpio *g = gpiochip_get_data(gc);
	irq_hw_number_t hw = irqd_to_hwirq(d);

	gpiochip_enable_irq(gc, hw);
	WRITE_ONCE(g->irq_enabled[hw], true);
}

static int spi_sim_gpio_irq_set_type(struct irq_data *d, unsigned int type)
{
	struct gpio_chip *gc = irq_data_get_irq_chip_data(d);
	struct spi_sim_gpio *g = gpiochip_get_data(gc);

	if (type & ~IRQ_TYPE_EDGE_BOTH)
		return -EINVAL; /* edges only */
	WRITE_ONCE(g->irq_type[irqd_to_hwirq(d)], type);
	return 0;
}

static const struct irq_chip spi_sim_gpio_irq_chip = {
	.name = "spi-sim-gpio",
	.irq_mask = spi_sim_gpio_irq_mask,
	.irq_unmask = spi_sim_gpio_irq_unmask,
	.irq_set_type = spi_sim_gpio_irq_set_type,
	.flags = IRQCHIP_IMMUTABLE,
	GPIOCHIP_IRQ_RESOURCE_HELPERS,
};

/*
 * Registers n input lines (names[0..n-1]) as the GPIO chip `label` (user space finds it with
 * gpiod_chip_open_by_label), every line starting at level 0. Device-managed.
 */
static inline int spi_sim_gpio_add(struct device *dev, struct spi_sim_gpio *g, const char *label,
				   const char *const *names, unsigned int n)
{
	struct gpio_irq_chip *girq;

	if (n == 0 || n > SPI_SIM_GPIO_MAX_LINES)
		return -EINVAL;
	g->gc.label = label;
	g->gc.parent = dev;
	g->gc.owner = THIS_MODULE;
	g->gc.base = -1;
	g->gc.ngpio = (u16)n;
	g->gc.names = names;
	g->gc.can_sleep = false;
	g->gc.get_direction = spi_sim_gpio_get_direction;
	g->gc.direction_input = spi_sim_gpio_direction_input;
	g->gc.get = spi_sim_gpio_get;
	girq = &g->gc.irq;
	gpio_irq_chip_set_chip(girq, &spi_sim_gpio_irq_chip);
	girq->handler = handle_simple_irq;
	girq->default_type = IRQ_TYPE_NONE;
	return devm_gpiochip_add_data(dev, &g->gc, g);
}

#endif /* SPI_SIM_GPIO_H */
