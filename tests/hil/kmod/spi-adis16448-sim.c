// SPDX-License-Identifier: GPL-2.0
/*
 * spi-adis16448-sim: an emulated Analog Devices ADIS16448 (BMLZ) behind a virtual SPI controller,
 * chip select bound to spidev, with its DIO1/DIO2 pins as the two input lines of a GPIO chip of
 * this module (label "adis16448-sim", interrupt-capable), so user space drives it exactly as the
 * real chip on /dev/spidevB.0 with DIO1 on a SoC GPIO (tests/hil/adis16448_hil_test.cpp).
 * Debian's kernel has neither a virtual SPI controller nor gpio-sim; the data-ready edges are
 * raised from the sample timer through the GPIO chip's own interrupt domain, so gpiolib-cdev
 * stamps them in its hard interrupt handler as it does for a SoC GPIO.
 *
 * What is emulated (datasheet rev. D, "Serial Peripheral Interface", "User Register Map",
 * "Burst Mode Data Collection", MSC_CTRL/SMPL_PRD/SENS_AVG/DIAG_STAT/GLOB_CMD descriptions):
 *   - SPI mode 3, 16-bit frames MSB first; a frame ends when chip select rises (a transfer with
 *     cs_change, or the end of the message); several words with chip select held are one frame
 *     each, except after a burst command.
 *   - Read: DIN bit 15 = 0, address bits 14:8 (bit 8 ignored: 16-bit registers at even
 *     addresses); the register comes out on DOUT during the *next* frame, also across messages.
 *   - Write: DIN bit 15 = 1, address bits 14:8, data bits 7:0: one byte per frame (even address
 *     = low byte). A frame after a write or a burst outputs 0x0000.
 *   - Burst: a read of GLOB_CMD (0x3E00); with chip select held the chip then clocks out
 *     DIAG_STAT, X/Y/Z GYRO, X/Y/Z ACCL, X/Y/Z MAGN, BARO_OUT, TEMP_OUT and, with MSC_CTRL bit 4,
 *     the CRC-16 (CCITT variant, LSB first, over XGYRO..TEMP_OUT low byte first, complemented,
 *     bytes swapped; checked at load against ADI's worked example in crc16adis.m, 0x9AF4).
 *   - DIAG_STAT: read (register or burst) returns and clears it. Bit 3 is set by a frame whose
 *     clock count is not a multiple of 16 (an odd byte count here); bits 15:10 and 5 after a
 *     self-test from the self_test_fail parameter.
 *   - GLOB_CMD bit 7: software reset (registers to their reset values, the sample grid
 *     restarts). MSC_CTRL bit 10: self-test, reads set for 45 ms then clears itself; bit 11 (memory
 *     test) clears at once. PROD_ID from a parameter (0x4040).
 *   - Reset values: MSC_CTRL 0x0006 (data ready on DIO1, active high, enabled), SMPL_PRD 0x0001
 *     (internal clock, D = 0: 819.2 SPS), SENS_AVG 0x0402 (+-1000 deg/s, B = 2).
 *   - Samples on the chip's own clock, clock_ppm fast against CLOCK_MONOTONIC: instant n of the
 *     grid is grid_origin_ns + floor(n * period_ps / 1000) with period_ps = 2^D * 1220703125 ps
 *     / (1 + clock_ppm 1e-6) (819.2 / 2^D SPS); the grid restarts one period after a reset or
 *     SMPL_PRD change; SMPL_PRD bit 0 = 0 (external clock on DIO2) stops sampling (not emulated).
 *     An hrtimer (hard interrupt context) at each instant updates the output registers and, with
 *     MSC_CTRL bit 2, drives the data-ready line (DIO1, or DIO2 with bit 0) inactive then
 *     active: one active edge per sample (rising with bit 1 set). A timer late by more than a
 *     period (a stalled vCPU) produces the missed samples at once: the registers hold the
 *     newest, one edge is raised, and the others count in late_samples. The registers change
 *     when the timer fires, together with the edge: a late firing delays both, as if the chip's
 *     update and the host's interrupt were one event (a real chip updates on time and only the
 *     host's stamp is late); max_late_ns and late_fires say how late the guest ran.
 *   - The pattern, sample k counting from 0 since the last reset (one physical motion, scaled
 *     by the SENS_AVG range: m = 1, 2, 4 LSB per 0.04 deg/s at +-1000, 500, 250):
 *       gyro  x = +25 m (1 deg/s), y = -50 m (-2 deg/s), z = m * round(2000 sin(2 pi k / 50))
 *       accel x = +120, y = -240, z = +1200 (0.833 mg/LSB)
 *       mag   x = (k >> 16) & 0x7FFF, y = 0x0700, z = -2800; BARO_OUT = k & 0xFFFF
 *       TEMP_OUT 0x0FAF (-81: 25.017 degC)
 *     so the sample number is visible in every burst (BARO_OUT, XMAGN_OUT).
 *
 * Parameters (writable in /sys/module/spi_adis16448_sim/parameters/):
 *   clock_ppm       the chip clock's rate error (+: fast), taken at the next reset (default 0)
 *   prod_id         the PROD_ID value (default 16448 = 0x4040)
 *   self_test_fail  DIAG_STAT bits the next self-tests leave (e.g. 0x0820: gyro Y failed)
 *   no_crc_bit      1: MSC_CTRL bit 4 is not writable (an ADIS16448AMLZ)
 *   bad_crc         the next N bursts with the CRC enabled carry a CRC with bit 0 flipped
 *   diag_inject, diag_frames   DIAG_STAT bits ORed into the next diag_frames bursts
 *   brownout        write 1: the chip resets itself at the next message (host not told)
 *   max_late_ns     the largest delay of a timer firing after its sample instant (write 0 to restart)
 * Read-only: samples, late_samples, late_fires (firings more than a quarter period late: the
 * edge, and the register update with it, came that much after the instant), dr_edges, bursts, messages, spi_errors, crc_corrupted,
 * bad_crc_k (sample number of the last burst corrupted), grid_origin_ns, grid_k0 (k of instant
 * 0), period_ps.
 *
 * Not emulated: the Bartlett filter (SENS_AVG B is stored, the output is unfiltered), the
 * external clock, DIO3/DIO4 and GPIO_CTRL, flash, bias/null commands, the magnetometer and
 * barometer update rates and DIAG_STAT bit 7 (their "new data" flag), torn bursts, tSTALL and
 * SCLK limits (the controller accepts up to 2 MHz and nothing checks timing).
 */
#include <linux/hrtimer.h>
#include <linux/ktime.h>
#include <linux/math64.h>
#include <linux/module.h>
#include <linux/platform_device.h>
#include <linux/slab.h>
#include <linux/spi/spi.h>
#include <linux/spinlock.h>

#include "spi-sim-chip.h"
#include "spi-sim-gpio.h"

/* Register addresses (datasheet "User Register Map"). */
#define R_FLASH_CNT 0x00
#define R_XGYRO_OUT 0x04
#define R_TEMP_OUT 0x18
#define R_GPIO_CTRL 0x32
#define R_MSC_CTRL 0x34
#define R_SMPL_PRD 0x36
#define R_SENS_AVG 0x38
#define R_DIAG_STAT 0x3C
#define R_GLOB_CMD 0x3E
#define R_PROD_ID 0x56

#define MSC_DR_DIO2 0x0001
#define MSC_DR_ACTIVE_HIGH 0x0002
#define MSC_DR_ENABLE 0x0004
#define MSC_BURST_CRC 0x0010
#define MSC_SELF_TEST 0x0400
#define MSC_MEMORY_TEST 0x0800
#define MSC_WRITABLE 0x0CD7 /* bits 0-2, 4, 6, 7, 10, 11 */
#define SMPL_WRITABLE 0x1F01
#define SENS_WRITABLE 0x0707
#define DIAG_SPI_FAIL 0x0008
#define GLOB_SOFTWARE_RESET 0x0080

#define SIM_OUT_WORDS 11       /* XGYRO_OUT .. TEMP_OUT */
#define SIM_BASE_PS 1220703125ULL /* 1 / 819.2 Hz in ps */
#define SIM_MAX_D 10           /* beyond, the period in ps overflows the grid arithmetic */
#define SIM_SELF_TEST_NS 45000000LL
#define SIM_IDLE_NS 100000000LL /* timer re-check while not sampling */

static int clock_ppm;
module_param(clock_ppm, int, 0644);
MODULE_PARM_DESC(clock_ppm, "chip clock rate error in ppm (+: fast), applied at the next reset");
static int prod_id = 0x4040;
module_param(prod_id, int, 0644);
MODULE_PARM_DESC(prod_id, "PROD_ID value");
static int self_test_fail;
module_param(self_test_fail, int, 0644);
MODULE_PARM_DESC(self_test_fail, "DIAG_STAT bits left by the next self-tests");
static bool no_crc_bit;
module_param(no_crc_bit, bool, 0644);
MODULE_PARM_DESC(no_crc_bit, "MSC_CTRL bit 4 not writable (ADIS16448AMLZ)");
static int bad_crc;
module_param(bad_crc, int, 0644);
MODULE_PARM_DESC(bad_crc, "corrupt the CRC of the next N bursts");
static int diag_inject;
module_param(diag_inject, int, 0644);
MODULE_PARM_DESC(diag_inject, "DIAG_STAT bits ORed into the next diag_frames bursts");
static int diag_frames;
module_param(diag_frames, int, 0644);
MODULE_PARM_DESC(diag_frames, "number of bursts diag_inject applies to");
static int brownout;
module_param(brownout, int, 0644);
MODULE_PARM_DESC(brownout, "1: the chip resets itself at the next message");
static unsigned long samples, late_samples, dr_edges, bursts, messages, spi_errors, crc_corrupted, bad_crc_k;
module_param(samples, ulong, 0444);
module_param(late_samples, ulong, 0444);
module_param(dr_edges, ulong, 0444);
module_param(bursts, ulong, 0444);
module_param(messages, ulong, 0444);
module_param(spi_errors, ulong, 0444);
module_param(crc_corrupted, ulong, 0444);
module_param(bad_crc_k, ulong, 0444);
static long max_late_ns;
module_param(max_late_ns, long, 0644);
MODULE_PARM_DESC(max_late_ns, "largest delay of a sample timer firing after its instant (write 0 to restart)");
static unsigned long late_fires;
module_param(late_fires, ulong, 0444);
static long grid_origin_ns;
static unsigned long grid_k0, period_ps;
module_param(grid_origin_ns, long, 0444);
module_param(grid_k0, ulong, 0444);
module_param(period_ps, ulong, 0444);

/* round(2000 sin(2 pi j / 50)), j = 0..49 */
static const s16 sim_sine[50] = {
	0, 251, 497, 736, 964, 1176, 1369, 1541, 1689, 1810, 1902, 1965, 1996, 1996, 1965, 1902, 1810,
	1689, 1541, 1369, 1176, 964, 736, 497, 251, 0, -251, -497, -736, -964, -1176, -1369, -1541,
	-1689, -1810, -1902, -1965, -1996, -1996, -1965, -1902, -1810, -1689, -1541, -1369, -1176, -964,
	-736, -497, -251};

struct adis_sim {
	spinlock_t lock;
	u16 regs[64];              /* by address / 2 */
	u16 out[SIM_OUT_WORDS];    /* the newest sample, XGYRO_OUT .. TEMP_OUT */
	u16 diag;                  /* DIAG_STAT, cleared when read */
	u16 pending;               /* DOUT of the next frame (the answer to the last read) */
	s64 self_test_end_ns;      /* 0: no self-test running */
	int ppm;
	/* sample grid */
	u64 period_ps;             /* 0: not sampling */
	s64 origin_ns;             /* instant 0 */
	u64 k0;                    /* sample number of instant 0 */
	u64 done;                  /* instants produced */
	u64 k_next;                /* the next sample's number since reset */
	bool rearm;                /* the grid changed: the timer must be re-armed */
	/* frame decoding within one chip-select span */
	unsigned int span_pos;     /* bytes since chip select fell */
	u8 first_byte;
	bool in_burst;
	u16 burst[13];
	/* data-ready pins DIO1, DIO2 */
	struct hrtimer timer;
	struct spi_sim_gpio gpio;
};

/* CRC-16 as ADI's crc16adis.m: initial 0xFFFF, polynomial 0x1021 with a right-shifting register,
 * bytes LSB first, complemented, bytes swapped. */
static u16 sim_crc16(const u8 *bytes, unsigned int n)
{
	u16 crc = 0xFFFF;
	unsigned int i, b;

	for (i = 0; i < n; i++) {
		u8 d = bytes[i];

		for (b = 0; b < 8; b++) {
			bool fb = (crc ^ d) & 1;

			crc >>= 1;
			if (fb)
				crc ^= 0x1021;
			d >>= 1;
		}
	}
	crc = ~crc;
	return (u16)((crc << 8) | (crc >> 8));
}

static u16 sim_burst_crc(const u16 *w)
{
	u8 b[2 * SIM_OUT_WORDS];
	unsigned int i;

	for (i = 0; i < SIM_OUT_WORDS; i++) {
		b[2 * i] = w[i] & 0xFF; /* low byte first */
		b[2 * i + 1] = w[i] >> 8;
	}
	return sim_crc16(b, sizeof(b));
}

static u16 *reg(struct adis_sim *s, u8 addr)
{
	return &s->regs[(addr & 0x7E) >> 1];
}

static void sim_make_sample(struct adis_sim *s, u64 k)
{
	unsigned int range = (*reg(s, R_SENS_AVG) >> 8) & 0x7;
	s32 m = range == 1 ? 4 : range == 2 ? 2 : 1;
	u64 q = k;
	u32 j = do_div(q, 50);

	s->out[0] = (u16)(s16)(25 * m);
	s->out[1] = (u16)(s16)(-50 * m);
	s->out[2] = (u16)(s16)(sim_sine[j] * m);
	s->out[3] = (u16)(s16)120;
	s->out[4] = (u16)(s16)-240;
	s->out[5] = (u16)(s16)1200;
	s->out[6] = (u16)((k >> 16) & 0x7FFF);
	s->out[7] = 0x0700;
	s->out[8] = (u16)(s16)-2800;
	s->out[9] = (u16)(k & 0xFFFF);
	s->out[10] = 0x0FAF;
}

/* The grid restarts one period from now at the rate SMPL_PRD gives (none: external clock). */
static void sim_restart_grid(struct adis_sim *s)
{
	u16 smpl = *reg(s, R_SMPL_PRD);
	unsigned int d = min_t(unsigned int, (smpl >> 8) & 0x1F, SIM_MAX_D);

	s->rearm = true;
	s->k0 = s->k_next;
	s->done = 0;
	if (!(smpl & 0x0001)) {
		s->period_ps = 0;
		return;
	}
	s->period_ps = div_u64((SIM_BASE_PS << d) * 1000000ULL, (u32)(1000000 + s->ppm));
	s->origin_ns = ktime_get_ns() + (s64)div_u64(s->period_ps, 1000);
	WRITE_ONCE(grid_origin_ns, (long)s->origin_ns);
	WRITE_ONCE(grid_k0, (unsigned long)s->k0);
	WRITE_ONCE(period_ps, (unsigned long)s->period_ps);
}

static void sim_reset(struct adis_sim *s)
{
	memset(s->regs, 0, sizeof(s->regs));
	*reg(s, R_MSC_CTRL) = 0x0006;
	*reg(s, R_SMPL_PRD) = 0x0001;
	*reg(s, R_SENS_AVG) = 0x0402;
	*reg(s, R_FLASH_CNT) = 0x0011;
	s->diag = 0;
	s->pending = 0;
	s->self_test_end_ns = 0;
	s->ppm = clamp(READ_ONCE(clock_ppm), -100000, 100000);
	s->k_next = 0;
	sim_make_sample(s, 0);
	sim_restart_grid(s);
}

static void sim_finish_self_test(struct adis_sim *s)
{
	if (s->self_test_end_ns && ktime_get_ns() >= s->self_test_end_ns) {
		s->self_test_end_ns = 0;
		*reg(s, R_MSC_CTRL) &= ~MSC_SELF_TEST;
		s->diag |= (u16)READ_ONCE(self_test_fail);
	}
}

static u16 sim_read_reg(struct adis_sim *s, u8 addr)
{
	u16 v;

	addr &= 0x7E;
	if (addr >= R_XGYRO_OUT && addr <= R_TEMP_OUT)
		return s->out[(addr - R_XGYRO_OUT) / 2];
	switch (addr) {
	case R_DIAG_STAT:
		v = s->diag;
		s->diag = 0;
		return v;
	case R_PROD_ID:
		return (u16)READ_ONCE(prod_id);
	case R_GLOB_CMD:
		return 0;
	default:
		return *reg(s, addr);
	}
}

static void sim_write_byte(struct adis_sim *s, u8 addr, u8 data)
{
	bool high = addr & 1;
	u8 base = addr & 0x7E;
	u16 *r = reg(s, base), old = *r, v, mask;

	v = high ? (u16)((old & 0x00FF) | (data << 8)) : (u16)((old & 0xFF00) | data);
	switch (base) {
	case R_GLOB_CMD:
		if (!high && (data & GLOB_SOFTWARE_RESET))
			sim_reset(s);
		return; /* commands are not stored */
	case R_MSC_CTRL:
		mask = MSC_WRITABLE & ~(READ_ONCE(no_crc_bit) ? MSC_BURST_CRC : 0);
		v = (old & ~mask) | (v & mask);
		if ((v & MSC_SELF_TEST) && !(old & MSC_SELF_TEST))
			s->self_test_end_ns = ktime_get_ns() + SIM_SELF_TEST_NS;
		v &= ~MSC_MEMORY_TEST; /* finishes at once here */
		*r = v;
		return;
	case R_SMPL_PRD:
		*r = (old & ~SMPL_WRITABLE) | (v & SMPL_WRITABLE);
		if (*r != old)
			sim_restart_grid(s);
		return;
	case R_SENS_AVG:
		*r = (old & ~SENS_WRITABLE) | (v & SENS_WRITABLE);
		return;
	case R_GPIO_CTRL:
		*r = v;
		return;
	default:
		return; /* output, status and identification registers are read-only */
	}
}

/* A 16-bit word has been clocked in: decode it; returns nothing, sets what the next word outputs. */
static void sim_word(struct adis_sim *s, unsigned int word_index, u16 w)
{
	unsigned int i;

	if (s->in_burst)
		return; /* DIN is ignored while the burst clocks out */
	if (w & 0x8000) {
		sim_write_byte(s, (w >> 8) & 0x7F, w & 0xFF);
		s->pending = 0;
		return;
	}
	if (((w >> 8) & 0x7E) == R_GLOB_CMD && word_index == 0) {
		/* Burst: DIAG_STAT and the outputs, latched now, out in the following words. */
		s->in_burst = true;
		bursts++;
		s->burst[0] = s->diag;
		s->diag = 0;
		if (READ_ONCE(diag_frames) > 0) {
			WRITE_ONCE(diag_frames, READ_ONCE(diag_frames) - 1);
			s->burst[0] |= (u16)READ_ONCE(diag_inject);
		}
		for (i = 0; i < SIM_OUT_WORDS; i++)
			s->burst[1 + i] = s->out[i];
		s->burst[12] = 0;
		if (*reg(s, R_MSC_CTRL) & MSC_BURST_CRC) {
			s->burst[12] = sim_burst_crc(s->out);
			if (READ_ONCE(bad_crc) > 0) {
				WRITE_ONCE(bad_crc, READ_ONCE(bad_crc) - 1);
				s->burst[12] ^= 0x0001;
				crc_corrupted++;
				bad_crc_k = (unsigned long)(s->k_next - 1);
			}
		}
		s->pending = 0;
		return;
	}
	s->pending = sim_read_reg(s, (w >> 8) & 0x7F);
}

/* One byte in chip-select span position pos: returns DOUT. */
static u8 sim_byte(struct adis_sim *s, u8 in)
{
	unsigned int pos = s->span_pos++, wi = pos / 2;
	u16 out;

	if (s->in_burst)
		out = wi >= 1 && wi <= 13 ? s->burst[wi - 1] : 0;
	else
		out = s->pending;
	if (pos % 2 == 0) {
		s->first_byte = in;
		return out >> 8;
	}
	sim_word(s, wi, (u16)((s->first_byte << 8) | in));
	return out & 0xFF;
}

static void sim_span_end(struct adis_sim *s)
{
	if (s->span_pos % 2 != 0) { /* clocks not a multiple of 16: DIAG_STAT bit 3 */
		s->diag |= DIAG_SPI_FAIL;
		spi_errors++;
	}
	s->span_pos = 0;
	s->in_burst = false;
}

static s64 sim_instant_ns(const struct adis_sim *s, u64 n)
{
	return s->origin_ns + (s64)div_u64(n * s->period_ps, 1000);
}

static enum hrtimer_restart sim_tick(struct hrtimer *t)
{
	struct adis_sim *s = container_of(t, struct adis_sim, timer);
	unsigned long flags;
	s64 now, next;
	u16 msc = 0;
	bool edge = false;

	spin_lock_irqsave(&s->lock, flags);
	now = ktime_get_ns();
	sim_finish_self_test(s);
	if (s->period_ps == 0) {
		next = now + SIM_IDLE_NS;
	} else {
		u64 due = 0;

		if (now >= s->origin_ns) /* instants n with origin + floor(n P / 1000) <= now */
			due = div64_u64((u64)(now - s->origin_ns + 1) * 1000 - 1, s->period_ps) + 1;
		if (due > s->done) {
			s64 late = now - sim_instant_ns(s, due - 1);

			if (late > READ_ONCE(max_late_ns))
				WRITE_ONCE(max_late_ns, (long)late);
			if (late * 4000 > (s64)s->period_ps)
				late_fires++; /* more than a quarter period late */
			late_samples += (unsigned long)(due - s->done - 1);
			samples += (unsigned long)(due - s->done);
			s->k_next = s->k0 + due;
			s->done = due;
			sim_make_sample(s, s->k_next - 1);
			msc = *reg(s, R_MSC_CTRL);
			edge = msc & MSC_DR_ENABLE;
		}
		next = sim_instant_ns(s, s->done);
	}
	spin_unlock_irqrestore(&s->lock, flags);
	if (edge) {
		unsigned int line = msc & MSC_DR_DIO2 ? 1 : 0;
		int active = msc & MSC_DR_ACTIVE_HIGH ? 1 : 0;

		/* inactive while the registers update, then active: one active edge per sample */
		spi_sim_gpio_set(&s->gpio, line, !active);
		spi_sim_gpio_set(&s->gpio, line, active);
		dr_edges++;
	}
	hrtimer_set_expires(t, ns_to_ktime(next));
	return HRTIMER_RESTART;
}

static void sim_rearm(struct adis_sim *s)
{
	unsigned long flags;
	s64 next;

	hrtimer_cancel(&s->timer);
	spin_lock_irqsave(&s->lock, flags);
	s->rearm = false;
	next = s->period_ps ? sim_instant_ns(s, s->done) : ktime_get_ns() + SIM_IDLE_NS;
	spin_unlock_irqrestore(&s->lock, flags);
	hrtimer_start(&s->timer, ns_to_ktime(next), HRTIMER_MODE_ABS_HARD);
}

static int sim_transfer_one_message(struct spi_controller *ctlr, struct spi_message *msg)
{
	struct adis_sim *s = spi_controller_get_devdata(ctlr);
	struct spi_transfer *t;
	unsigned long flags;
	bool rearm;

	spin_lock_irqsave(&s->lock, flags);
	messages++;
	if (READ_ONCE(brownout)) {
		WRITE_ONCE(brownout, 0);
		sim_reset(s);
	}
	sim_finish_self_test(s);
	list_for_each_entry(t, &msg->transfers, transfer_list) {
		const u8 *tx = t->tx_buf;
		u8 *rx = t->rx_buf;
		unsigned int i;

		for (i = 0; i < t->len; i++) {
			u8 out = sim_byte(s, tx ? tx[i] : 0);

			if (rx)
				rx[i] = out;
		}
		msg->actual_length += t->len;
		/* chip select rises after a cs_change transfer (not the last) and at the end */
		if (t->cs_change || list_is_last(&t->transfer_list, &msg->transfers))
			sim_span_end(s);
	}
	rearm = s->rearm;
	spin_unlock_irqrestore(&s->lock, flags);
	if (rearm)
		sim_rearm(s);
	msg->status = 0;
	spi_finalize_current_message(ctlr);
	return 0;
}

static const char *const sim_line_names[2] = {"DIO1", "DIO2"};

static const struct spi_sim_chip_desc chip = {
	.modalias = "adis16448-sim",
	.controller_max_hz = 2000000, /* register access limit; bursts 1 MHz (the driver's job) */
	.device_max_hz = 1000000,
	.transfer_one_message = sim_transfer_one_message,
};

static int sim_probe(struct platform_device *pdev)
{
	struct spi_controller *ctlr;
	struct adis_sim *s;
	unsigned long flags;
	int ret;

	ctlr = devm_spi_alloc_master(&pdev->dev, sizeof(*s));
	if (!ctlr)
		return -ENOMEM;
	s = spi_controller_get_devdata(ctlr);
	spin_lock_init(&s->lock);
	hrtimer_init(&s->timer, CLOCK_MONOTONIC, HRTIMER_MODE_ABS_HARD);
	s->timer.function = sim_tick;

	/* DIO1/DIO2 (spi-sim-gpio.h) */
	ret = spi_sim_gpio_add(&pdev->dev, &s->gpio, "adis16448-sim", sim_line_names, 2);
	if (ret)
		return ret;

	spin_lock_irqsave(&s->lock, flags);
	sim_reset(s);
	spin_unlock_irqrestore(&s->lock, flags);

	ret = spi_sim_register_chip(&pdev->dev, ctlr, &chip);
	if (ret)
		return ret;
	platform_set_drvdata(pdev, s);
	sim_rearm(s);
	dev_info(&pdev->dev, "emulated ADIS16448 on SPI bus %d, chip select 0; DIO1/DIO2 on %s\n",
		 ctlr->bus_num, s->gpio.gc.label);
	return 0;
}

static int sim_remove(struct platform_device *pdev)
{
	struct adis_sim *s = platform_get_drvdata(pdev);

	if (s)
		hrtimer_cancel(&s->timer);
	return 0;
}

static struct platform_driver sim_driver = {
	.probe = sim_probe,
	.remove = sim_remove,
	.driver = { .name = "spi-adis16448-sim" },
};

static struct platform_device *sim_pdev;

static int __init sim_init(void)
{
	/* ADI's worked example (crc16adis.m): these 11 words, LSB first, give 0x9AF4. */
	static const u8 example[22] = {15, 0, 248, 255, 10, 0, 65, 254, 204, 255, 86,
				       4, 39, 2, 163, 253, 18, 244, 60, 193, 108, 255};

	if (sim_crc16(example, sizeof(example)) != 0x9AF4) {
		pr_err("spi-adis16448-sim: CRC-16 does not reproduce ADI's example\n");
		return -EINVAL;
	}
	return spi_sim_module_init(&sim_driver, &sim_pdev);
}

static void __exit sim_exit(void)
{
	spi_sim_module_exit(&sim_driver, sim_pdev);
}

module_init(sim_init);
module_exit(sim_exit);
MODULE_LICENSE("GPL");
MODULE_DESCRIPTION("Emulated ADIS16448 IMU behind a virtual SPI controller with DIO1 data ready, for spidev tests");
