// SPDX-License-Identifier: GPL-2.0
/*
 * spi-icm42688-sim: an emulated TDK InvenSense ICM-42688-P behind a virtual SPI controller, with
 * the chip select bound to spidev, so user space drives it exactly as it drives the real chip on
 * /dev/spidevB.0 (tests/hil/spi_imu_hil_test.cpp). Debian's kernel has no virtual SPI controller.
 *
 * What is emulated (DS-000347 section numbers):
 *   - SPI framing (9.4): byte 0 = address, bit 7 = read; the address increments after each byte
 *     except at FIFO_DATA (0x30), which a burst reads repeatedly; REG_BANK_SEL (0x76) in every bank.
 *   - Reset values of the registers the driver touches (14.x), WHO_AM_I 0x47, DEVICE_CONFIG soft
 *     reset (all registers, FIFO and the time-stamp counter restart), SIGNAL_PATH_RESET FIFO flush.
 *   - The FIFO (6.1): 2 KiB, packet structure 3 (16 bytes, big-endian, header 0x68) written at the
 *     ODR of GYRO_CONFIG0 while PWR_MGMT0 has gyro and accel in low-noise mode and FIFO_CONFIG is
 *     not bypass; stop-on-full keeps the oldest packets, stream mode drops them; an empty FIFO
 *     reads 0xFF. FIFO_COUNTH/L give the byte count (latched at FIFO_COUNTH).
 *   - Samples come from the chip's own clock, which runs clock_ppm fast against the kernel's
 *     CLOCK_MONOTONIC: sample k is at device time k * period (us), its 16-bit time stamp is that
 *     time modulo 2^16. Packets are generated lazily, whenever a message arrives, for every sample
 *     time that has passed: no timer.
 *   - The pattern (known to the test): accel (0, 0, +1 g), gyro x +16 LSB at +-2000 dps (both
 *     scaled with the full-scale codes), gyro z round(8192 sin(2 pi k / 50)) at 2000 dps,
 *     temperature byte 10 (29.8 degC). k counts sample times since the last soft reset.
 *
 * Parameters (writable in /sys/module/spi_icm42688_sim/parameters/):
 *   clock_ppm       the chip clock's rate error, taken at the next soft reset (default 0)
 *   fail_messages   the next N SPI messages fail with -EIO
 *   brownout        write 1: the chip resets itself at the next message (registers to defaults,
 *                   sensors off) without the host being told
 *   who_am_i        the WHO_AM_I value (default 0x47)
 * Read-only counters: samples_made, samples_lost (FIFO full), messages.
 *
 * Not emulated: the data-ready interrupt line (the driver's poll mode is used in the guest), the
 * self-test, FSYNC, APEX, the 20-bit packets, I2C.
 */
#include <linux/ktime.h>
#include <linux/math64.h>
#include <linux/module.h>
#include <linux/mutex.h>
#include <linux/platform_device.h>
#include <linux/slab.h>
#include <linux/spi/spi.h>

#include "spi-sim-chip.h"

#define SIM_FIFO_BYTES 2048
#define SIM_PACKET 16

/* Bank 0 addresses (DS-000347 14.1). */
#define R_DEVICE_CONFIG 0x11
#define R_FIFO_CONFIG 0x16
#define R_INT_STATUS 0x2D
#define R_FIFO_COUNTH 0x2E
#define R_FIFO_COUNTL 0x2F
#define R_FIFO_DATA 0x30
#define R_SIGNAL_PATH_RESET 0x4B
#define R_INTF_CONFIG0 0x4C
#define R_INTF_CONFIG1 0x4D
#define R_PWR_MGMT0 0x4E
#define R_GYRO_CONFIG0 0x4F
#define R_ACCEL_CONFIG0 0x50
#define R_TMST_CONFIG 0x54
#define R_FIFO_CONFIG1 0x5F
#define R_INT_CONFIG1 0x64
#define R_INT_SOURCE0 0x65
#define R_WHO_AM_I 0x75
#define R_REG_BANK_SEL 0x76

static int clock_ppm;
module_param(clock_ppm, int, 0644);
MODULE_PARM_DESC(clock_ppm, "chip clock rate error in ppm (+: fast), applied at the next soft reset");
static int fail_messages;
module_param(fail_messages, int, 0644);
MODULE_PARM_DESC(fail_messages, "fail the next N SPI messages with -EIO");
static int brownout;
module_param(brownout, int, 0644);
MODULE_PARM_DESC(brownout, "1: the chip resets itself at the next message");
static int who_am_i = 0x47;
module_param(who_am_i, int, 0644);
MODULE_PARM_DESC(who_am_i, "WHO_AM_I value");
static unsigned long samples_made, samples_lost, messages;
module_param(samples_made, ulong, 0444);
module_param(samples_lost, ulong, 0444);
module_param(messages, ulong, 0444);

/* round(8192 sin(2 pi j / 50)), j = 0..49 */
static const s16 sim_sine[50] = {
	0, 1027, 2037, 3016, 3947, 4815, 5608, 6312, 6917, 7412, 7791, 8047, 8176, 8176, 8047, 7791, 7412,
	6917, 6312, 5608, 4815, 3947, 3016, 2037, 1027, 0, -1027, -2037, -3016, -3947, -4815, -5608, -6312,
	-6917, -7412, -7791, -8047, -8176, -8176, -8047, -7791, -7412, -6917, -6312, -5608, -4815, -3947,
	-3016, -2037, -1027};

struct icm_sim {
	struct mutex lock;
	u8 regs[5][128];
	u8 bank;
	u8 fifo[SIM_FIFO_BYTES];
	unsigned int head, count; /* ring */
	unsigned int latched;      /* FIFO_COUNT latched at FIFO_COUNTH */
	s64 reset_ns;              /* CLOCK_MONOTONIC at the last reset */
	int ppm;
	s64 period_us;             /* 0: sensors off or no valid ODR */
	u64 next_k;                /* next sample number (device time next_k * period_us) */
	u64 k0;                    /* samples before the current ODR started (k0 * old period) */
	s64 t0_us;                 /* device time at which the current ODR started */
};

static s64 sim_device_us(const struct icm_sim *s)
{
	s64 dt = ktime_get_ns() - s->reset_ns;
	/* device time runs (1 + ppm 1e-6) times as fast as CLOCK_MONOTONIC */
	return div_s64(dt, 1000) + div_s64(div_s64(dt, 1000) * s->ppm, 1000000);
}

static s64 sim_period_us(u8 code)
{
	switch (code & 0x0F) {
	case 0x03: return 125;
	case 0x04: return 250;
	case 0x05: return 500;
	case 0x06: return 1000;
	case 0x0F: return 2000;
	case 0x07: return 5000;
	case 0x08: return 10000;
	case 0x09: return 20000;
	case 0x0A: return 40000;
	default: return 0; /* 32/16 kHz and the low rates: not emulated */
	}
}

static bool sim_sampling(const struct icm_sim *s)
{
	return (s->regs[0][R_PWR_MGMT0] & 0x0F) == 0x0F && (s->regs[0][R_FIFO_CONFIG] & 0xC0) != 0 &&
	       (s->regs[0][R_FIFO_CONFIG1] & 0x03) == 0x03 && s->period_us > 0;
}

static s16 sim_scale(s32 v, unsigned int shift)
{
	v *= 1 << shift;
	return (s16)clamp(v, -32767, 32767);
}

static void sim_push_packet(struct icm_sim *s, u64 k, s64 dev_us)
{
	unsigned int gfs = s->regs[0][R_GYRO_CONFIG0] >> 5, afs = s->regs[0][R_ACCEL_CONFIG0] >> 5;
	s16 v[6];
	u8 p[SIM_PACKET];
	unsigned int i;
	u16 ts = (u16)(dev_us & 0xFFFF);

	v[0] = 0;
	v[1] = 0;
	v[2] = sim_scale(2048, afs);                       /* +1 g on z at 16/2^afs g */
	v[3] = sim_scale(16, gfs);                         /* +0.98 dps on x */
	v[4] = 0;
	v[5] = sim_scale(sim_sine[do_div(k, 50)], gfs);    /* the sine on z */
	p[0] = 0x68; /* accel, gyro, ODR time stamp */
	for (i = 0; i < 6; i++) {
		p[1 + 2 * i] = (u8)((u16)v[i] >> 8);
		p[2 + 2 * i] = (u8)((u16)v[i] & 0xFF);
	}
	p[13] = 10;
	p[14] = ts >> 8;
	p[15] = ts & 0xFF;

	if (s->count + SIM_PACKET > SIM_FIFO_BYTES) {
		if ((s->regs[0][R_FIFO_CONFIG] & 0xC0) == 0x40) { /* stream: the oldest packet goes */
			s->head = (s->head + SIM_PACKET) % SIM_FIFO_BYTES;
			s->count -= SIM_PACKET;
		} else { /* stop-on-full: the new one is lost */
			s->regs[0][R_INT_STATUS] |= 0x02;
			samples_lost++;
			return;
		}
	}
	for (i = 0; i < SIM_PACKET; i++)
		s->fifo[(s->head + s->count + i) % SIM_FIFO_BYTES] = p[i];
	s->count += SIM_PACKET;
	samples_made++;
}

/* Every sample whose device time has passed goes into the FIFO (or is lost). */
static void sim_generate(struct icm_sim *s)
{
	s64 now_us = sim_device_us(s);
	u64 due;

	if (s->period_us <= 0)
		return;
	if (now_us < s->t0_us)
		return;
	due = s->k0 + div64_s64(now_us - s->t0_us, s->period_us); /* last sample due */
	if (!sim_sampling(s)) {
		s->next_k = due + 1;
		return;
	}
	if (due >= s->next_k + SIM_FIFO_BYTES / SIM_PACKET + 1 &&
	    (s->regs[0][R_FIFO_CONFIG] & 0xC0) != 0x40) {
		/* long stall: only what fits can be stored; skip the rest at once */
		u64 room = (SIM_FIFO_BYTES - s->count) / SIM_PACKET;
		u64 last = s->next_k + room;

		while (s->next_k < last) {
			sim_push_packet(s, s->next_k, s->t0_us + (s64)(s->next_k - s->k0) * s->period_us);
			s->next_k++;
		}
		samples_lost += due + 1 - s->next_k;
		s->regs[0][R_INT_STATUS] |= 0x02;
		s->next_k = due + 1;
		return;
	}
	while (s->next_k <= due) {
		sim_push_packet(s, s->next_k, s->t0_us + (s64)(s->next_k - s->k0) * s->period_us);
		s->next_k++;
	}
}

/* A new ODR (or sensors switched on): the grid restarts at the next whole period from now. */
static void sim_restart_grid(struct icm_sim *s)
{
	s64 now_us = sim_device_us(s);

	s->period_us = sim_period_us(s->regs[0][R_GYRO_CONFIG0]);
	s->k0 = s->next_k;
	s->t0_us = s->period_us > 0 ? now_us + s->period_us : now_us;
}

static void sim_reset(struct icm_sim *s)
{
	memset(s->regs, 0, sizeof(s->regs));
	s->regs[0][R_GYRO_CONFIG0] = 0x06;
	s->regs[0][R_ACCEL_CONFIG0] = 0x06;
	s->regs[0][R_TMST_CONFIG] = 0x23;
	s->regs[0][R_INTF_CONFIG0] = 0x30;
	s->regs[0][R_INTF_CONFIG1] = 0x91;
	s->regs[0][R_INT_CONFIG1] = 0x10;
	s->regs[0][R_INT_SOURCE0] = 0x10;
	s->bank = 0;
	s->head = s->count = s->latched = 0;
	s->ppm = READ_ONCE(clock_ppm);
	s->reset_ns = ktime_get_ns();
	s->next_k = 0;
	s->k0 = 0;
	s->t0_us = 0;
	s->period_us = sim_period_us(s->regs[0][R_GYRO_CONFIG0]);
}

static u8 sim_read(struct icm_sim *s, u8 addr, bool first)
{
	u8 v;

	if (addr == R_REG_BANK_SEL)
		return s->bank;
	if (s->bank != 0)
		return s->regs[s->bank][addr];
	switch (addr) {
	case R_WHO_AM_I:
		return (u8)READ_ONCE(who_am_i);
	case R_FIFO_COUNTH:
		s->latched = s->count;
		return s->latched >> 8;
	case R_FIFO_COUNTL:
		return (first ? s->count : s->latched) & 0xFF;
	case R_INT_STATUS:
		v = s->regs[0][R_INT_STATUS];
		s->regs[0][R_INT_STATUS] = 0; /* clear on read */
		return v;
	case R_FIFO_DATA:
		if (s->count == 0)
			return 0xFF;
		v = s->fifo[s->head];
		s->head = (s->head + 1) % SIM_FIFO_BYTES;
		s->count--;
		return v;
	default:
		return s->regs[0][addr];
	}
}

static void sim_write(struct icm_sim *s, u8 addr, u8 v)
{
	u8 old;

	if (addr == R_REG_BANK_SEL) {
		s->bank = v & 0x07;
		if (s->bank > 4)
			s->bank = 4;
		return;
	}
	if (s->bank != 0) {
		s->regs[s->bank][addr] = v;
		return;
	}
	old = s->regs[0][addr];
	switch (addr) {
	case R_DEVICE_CONFIG:
		if (v & 0x01)
			sim_reset(s);
		else
			s->regs[0][addr] = v;
		return;
	case R_SIGNAL_PATH_RESET:
		if (v & 0x02)
			s->head = s->count = 0;
		return;
	case R_WHO_AM_I:
	case R_FIFO_COUNTH:
	case R_FIFO_COUNTL:
	case R_FIFO_DATA:
	case R_INT_STATUS:
		return; /* read-only */
	default:
		s->regs[0][addr] = v;
	}
	if ((addr == R_GYRO_CONFIG0 && ((old ^ v) & 0x0F)) ||
	    (addr == R_PWR_MGMT0 && (old & 0x0F) != 0x0F && (v & 0x0F) == 0x0F))
		sim_restart_grid(s);
}

static int sim_transfer_one_message(struct spi_controller *ctlr, struct spi_message *msg)
{
	struct icm_sim *s = spi_controller_get_devdata(ctlr);
	struct spi_transfer *t;
	int status = 0;

	mutex_lock(&s->lock);
	messages++;
	if (READ_ONCE(brownout)) {
		WRITE_ONCE(brownout, 0);
		sim_generate(s);
		sim_reset(s);
	}
	if (READ_ONCE(fail_messages) > 0) {
		WRITE_ONCE(fail_messages, READ_ONCE(fail_messages) - 1);
		status = -EIO;
		goto out;
	}
	sim_generate(s);
	/* Chip select stays asserted for the whole message: one address phase per message. */
	{
		unsigned int pos = 0;
		u8 addr = 0;
		bool rd = false;

		list_for_each_entry(t, &msg->transfers, transfer_list) {
			const u8 *tx = t->tx_buf;
			u8 *rx = t->rx_buf;
			unsigned int i;

			for (i = 0; i < t->len; i++, pos++) {
				u8 in = tx ? tx[i] : 0, out = 0;

				if (pos == 0) {
					addr = in & 0x7F;
					rd = in & 0x80;
				} else if (rd) {
					out = sim_read(s, addr, pos == 1);
					if (!(s->bank == 0 && addr == R_FIFO_DATA))
						addr = (addr + 1) & 0x7F;
				} else {
					sim_write(s, addr, in);
					if (!(s->bank == 0 && addr == R_FIFO_DATA))
						addr = (addr + 1) & 0x7F;
				}
				if (rx)
					rx[i] = out;
			}
			msg->actual_length += t->len;
		}
	}
out:
	mutex_unlock(&s->lock);
	msg->status = status;
	spi_finalize_current_message(ctlr);
	return status;
}

static const struct spi_sim_chip_desc chip = {
	.modalias = "icm42688-sim",
	.controller_max_hz = 24000000, /* the chip's SPI limit (DS-000347 table 7) */
	.device_max_hz = 24000000,
	.transfer_one_message = sim_transfer_one_message,
};

static int sim_probe(struct platform_device *pdev)
{
	struct spi_controller *ctlr;
	struct icm_sim *s;
	int ret;

	ctlr = devm_spi_alloc_master(&pdev->dev, sizeof(*s));
	if (!ctlr)
		return -ENOMEM;
	s = spi_controller_get_devdata(ctlr);
	mutex_init(&s->lock);
	sim_reset(s);
	ret = spi_sim_register_chip(&pdev->dev, ctlr, &chip);
	if (ret)
		return ret;
	dev_info(&pdev->dev, "emulated ICM-42688-P on SPI bus %d, chip select 0\n", ctlr->bus_num);
	return 0;
}

static struct platform_driver sim_driver = {
	.probe = sim_probe,
	.driver = { .name = "spi-icm42688-sim" },
};

static struct platform_device *sim_pdev;

static int __init sim_init(void)
{
	return spi_sim_module_init(&sim_driver, &sim_pdev);
}

static void __exit sim_exit(void)
{
	spi_sim_module_exit(&sim_driver, sim_pdev);
}

module_init(sim_init);
module_exit(sim_exit);
MODULE_LICENSE("GPL");
MODULE_DESCRIPTION("Emulated ICM-42688-P IMU behind a virtual SPI controller, for spidev tests");
