// SPDX-License-Identifier: GPL-2.0
/*
 * spi-icm42688-sim: an emulated TDK InvenSense ICM-42688-P behind a virtual SPI controller, with
 * the chip select bound to spidev, and its INT1 pin as the one input line of a GPIO chip of this
 * module (label "icm42688-sim", interrupt-capable, spi-sim-gpio.h), so user space drives it exactly
 * as it drives the real chip on /dev/spidevB.0 with INT1 on a SoC GPIO
 * (tests/hil/spi_imu_hil_test.cpp). Debian's kernel has no virtual SPI controller and no gpio-sim.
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
 *     CLOCK_MONOTONIC: device time d (us since the last soft reset) is at CLOCK_MONOTONIC
 *     grid_reset_ns + 1000 d / (1 + clock_ppm 1e-6); the ODR grid restarts one period after a
 *     GYRO_CONFIG0 ODR change or the sensors being switched on, sample k then at device time
 *     grid_t0_us + (k - grid_k0) grid_period_us, its 16-bit time stamp that time modulo 2^16.
 *     An hrtimer (hard interrupt context) at each sample instant writes the packet into the FIFO
 *     and raises the interrupt on INT1 in the same step, so packets and edges agree. A timer late
 *     by more than a period (a stalled vCPU) writes the missed packets at once, each with its own
 *     time stamp, and raises one edge (late_samples counts the others, late_fires the firings
 *     more than a quarter period late, max_late_ns the worst): as if the chip's FIFO write and
 *     the host's interrupt were one event (a real chip writes on time and only the host is late).
 *   - INT1 (14.5 INT_CONFIG, 14.43 INT_CONFIG1, 14.44 INT_SOURCE0, 14.15 INT_STATUS): the sources
 *     UI_DRDY (every sample), FIFO_THS (the FIFO count reaches FIFO_WM, FIFO_CONFIG2/3 in bytes or
 *     records by INTF_CONFIG0 FIFO_COUNT_REC; every sample at or above it with FIFO_CONFIG1
 *     FIFO_WM_GT_TH, else only when crossing it; FIFO_WM 0 raises nothing) and FIFO_FULL (a packet
 *     found no room, or the FIFO has no room for the next) set their INT_STATUS bits (cleared on
 *     read) and, enabled in INT_SOURCE0, drive INT1: pulsed mode (INT1_MODE 0) an active pulse of
 *     100 us (8 us with INT_TPULSE_DURATION) per event, latched mode the line active while an
 *     enabled INT_STATUS bit is set, i.e. until INT_STATUS is read. INT1_POLARITY gives the active
 *     level; the drive circuit is ignored (open drain reads as if pulled up: the reset default,
 *     active low, idles high). With INT_ASYNC_RESET at its reset value 1 the pin stays inactive:
 *     DS-000347 says it must be 0 "for proper INT1 and INT2 pin operation", and a driver that
 *     forgets it should see no edges. A soft reset puts INT_CONFIG back to active low, so the idle
 *     line rises then (a rising edge a data-ready reader sees, as on a board with a pull-up).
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
 *   max_late_ns     the largest delay of a sample timer firing after its instant (write 0 to restart)
 * Read-only counters: samples_made (packets stored), samples_lost (FIFO full), messages,
 * late_samples, late_fires, int1_edges (active edges driven on INT1), and the grid: grid_reset_ns,
 * grid_ppm, grid_t0_us, grid_k0, grid_period_us (the test's source of every sample's true instant).
 *
 * Not emulated: INT2, the RESET_DONE/PLL_RDY/AGC/FSYNC interrupt sources, the 100 us minimum
 * de-assertion time (INT_TDEASSERT_DISABLE), the self-test, FSYNC, APEX, the 20-bit packets,
 * data registers outside the FIFO, I2C.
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

#define SIM_FIFO_BYTES 2048
#define SIM_PACKET 16

/* Bank 0 addresses (DS-000347 14.1). */
#define R_DEVICE_CONFIG 0x11
#define R_INT_CONFIG 0x14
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
#define R_FIFO_CONFIG2 0x60
#define R_FIFO_CONFIG3 0x61
#define R_INT_CONFIG1 0x64
#define R_INT_SOURCE0 0x65
#define R_WHO_AM_I 0x75
#define R_REG_BANK_SEL 0x76

#define INT_CONFIG_INT1_LATCHED 0x04   /* INT1_MODE */
#define INT_CONFIG_INT1_ACTIVE_HIGH 0x01
#define INT_CONFIG1_TPULSE_8US 0x40    /* INT_TPULSE_DURATION */
#define INT_CONFIG1_ASYNC_RESET 0x10
#define INT_STATUS_DATA_RDY 0x08       /* the INT_SOURCE0 enables have the same bit positions */
#define INT_STATUS_FIFO_THS 0x04
#define INT_STATUS_FIFO_FULL 0x02
#define INT1_SOURCES (INT_STATUS_DATA_RDY | INT_STATUS_FIFO_THS | INT_STATUS_FIFO_FULL)
#define INTF_CONFIG0_FIFO_COUNT_REC 0x40
#define FIFO_CONFIG1_WM_GT_TH 0x20
#define SIM_IDLE_NS 100000000LL        /* timer re-check while there is no ODR */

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
static unsigned long samples_made, samples_lost, messages, late_samples, late_fires, int1_edges;
module_param(samples_made, ulong, 0444);
module_param(samples_lost, ulong, 0444);
module_param(messages, ulong, 0444);
module_param(late_samples, ulong, 0444);
module_param(late_fires, ulong, 0444);
module_param(int1_edges, ulong, 0444);
static long max_late_ns;
module_param(max_late_ns, long, 0644);
MODULE_PARM_DESC(max_late_ns, "largest delay of a sample timer firing after its instant (write 0 to restart)");
static long grid_reset_ns, grid_t0_us, grid_period_us;
static int grid_ppm;
static unsigned long grid_k0;
module_param(grid_reset_ns, long, 0444);
module_param(grid_ppm, int, 0444);
module_param(grid_t0_us, long, 0444);
module_param(grid_k0, ulong, 0444);
module_param(grid_period_us, long, 0444);

/* round(8192 sin(2 pi j / 50)), j = 0..49 */
static const s16 sim_sine[50] = {
	0, 1027, 2037, 3016, 3947, 4815, 5608, 6312, 6917, 7412, 7791, 8047, 8176, 8176, 8047, 7791, 7412,
	6917, 6312, 5608, 4815, 3947, 3016, 2037, 1027, 0, -1027, -2037, -3016, -3947, -4815, -5608, -6312,
	-6917, -7412, -7791, -8047, -8176, -8176, -8047, -7791, -7412, -6917, -6312, -5608, -4815, -3947,
	-3016, -2037, -1027};

struct icm_sim {
	spinlock_t lock;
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
	bool rearm;                /* the grid changed: the timer must be re-armed */
	struct hrtimer timer;
	/* INT1 */
	struct spi_sim_gpio gpio;
	bool int1_active;          /* logical state; the line level follows INT1_POLARITY */
	s64 pulse_end_ns;          /* pulsed mode: when the active pulse ends */
};

static s64 sim_device_us(const struct icm_sim *s, s64 now_ns)
{
	s64 dt = now_ns - s->reset_ns;
	/* device time runs (1 + ppm 1e-6) times as fast as CLOCK_MONOTONIC */
	return div_s64(dt, 1000) + div_s64(div_s64(dt, 1000) * s->ppm, 1000000);
}

/* CLOCK_MONOTONIC of device time dev_us: d / (1 + ppm 1e-6) = d - d ppm / (1e6 + ppm). */
static s64 sim_host_ns(const struct icm_sim *s, s64 dev_us)
{
	s64 d_ns = dev_us * 1000;

	return s->reset_ns + d_ns - div_s64(d_ns * s->ppm, 1000000 + s->ppm);
}

static s64 sim_instant_ns(const struct icm_sim *s, u64 k)
{
	return sim_host_ns(s, s->t0_us + (s64)(k - s->k0) * s->period_us);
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

static bool sim_sensors_on(const struct icm_sim *s)
{
	return (s->regs[0][R_PWR_MGMT0] & 0x0F) == 0x0F && s->period_us > 0;
}

static bool sim_fifo_on(const struct icm_sim *s)
{
	return (s->regs[0][R_FIFO_CONFIG] & 0xC0) != 0 && (s->regs[0][R_FIFO_CONFIG1] & 0x03) == 0x03;
}

static s16 sim_scale(s32 v, unsigned int shift)
{
	v *= 1 << shift;
	return (s16)clamp(v, -32767, 32767);
}

/* Returns false when the packet found no room (stop-on-full). */
static bool sim_push_packet(struct icm_sim *s, u64 k, s64 dev_us)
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
			samples_lost++;
			return false;
		}
	}
	for (i = 0; i < SIM_PACKET; i++)
		s->fifo[(s->head + s->count + i) % SIM_FIFO_BYTES] = p[i];
	s->count += SIM_PACKET;
	samples_made++;
	return true;
}

/* The FIFO watermark in bytes (FIFO_CONFIG2/3, in records with FIFO_COUNT_REC); 0: none. */
static unsigned int sim_watermark_bytes(const struct icm_sim *s)
{
	unsigned int wm = s->regs[0][R_FIFO_CONFIG2] | ((s->regs[0][R_FIFO_CONFIG3] & 0x0F) << 8);

	return s->regs[0][R_INTF_CONFIG0] & INTF_CONFIG0_FIFO_COUNT_REC ? wm * SIM_PACKET : wm;
}

/* The first sample number whose instant is after now_ns. */
static u64 sim_first_not_due(const struct icm_sim *s, s64 now_ns)
{
	s64 d = sim_device_us(s, now_ns) - s->t0_us;
	u64 k = s->k0 + (d < 0 ? 0 : (u64)div64_s64(d, s->period_us) + 1);

	/* the estimate is on the device clock; settle it on the host instants (a step or two) */
	while (k > s->k0 && sim_instant_ns(s, k - 1) > now_ns)
		k--;
	while (sim_instant_ns(s, k) <= now_ns)
		k++;
	return k;
}

/*
 * Every sample whose instant has passed: into the FIFO (or lost), with the INT_STATUS bits it
 * raises. Returns the bits raised now. Called from the sample timer only.
 */
static u8 sim_generate(struct icm_sim *s, s64 now_ns)
{
	unsigned int before = s->count, wm, room;
	u64 end, n;
	s64 late;
	u8 bits = 0;
	bool stored_all = true;

	if (s->period_us <= 0)
		return 0;
	end = sim_first_not_due(s, now_ns);
	if (end <= s->next_k)
		return 0;
	if (!sim_sensors_on(s)) {
		s->next_k = end;
		return 0;
	}
	n = end - s->next_k;
	late = now_ns - sim_instant_ns(s, end - 1);
	if (late > READ_ONCE(max_late_ns))
		WRITE_ONCE(max_late_ns, (long)late);
	if (late * 4 > s->period_us * 1000)
		late_fires++; /* more than a quarter period late */
	late_samples += (unsigned long)(n - 1);
	bits |= INT_STATUS_DATA_RDY; /* the data registers hold the newest sample */
	if (!sim_fifo_on(s)) {
		s->next_k = end;
		goto out;
	}
	room = (SIM_FIFO_BYTES - s->count) / SIM_PACKET;
	if (n > room + 1 && (s->regs[0][R_FIFO_CONFIG] & 0xC0) != 0x40) {
		/* long stall, stop-on-full: only what fits is stored; skip the rest at once */
		u64 last = s->next_k + room;

		while (s->next_k < last) {
			sim_push_packet(s, s->next_k, s->t0_us + (s64)(s->next_k - s->k0) * s->period_us);
			s->next_k++;
		}
		samples_lost += (unsigned long)(end - s->next_k);
		stored_all = false;
		s->next_k = end;
	} else {
		while (s->next_k < end) {
			if (!sim_push_packet(s, s->next_k, s->t0_us + (s64)(s->next_k - s->k0) * s->period_us))
				stored_all = false;
			s->next_k++;
		}
	}
	if (!stored_all || s->count + SIM_PACKET > SIM_FIFO_BYTES)
		bits |= INT_STATUS_FIFO_FULL;
	wm = sim_watermark_bytes(s);
	if (wm > 0 && s->count >= wm &&
	    ((s->regs[0][R_FIFO_CONFIG1] & FIFO_CONFIG1_WM_GT_TH) || before < wm))
		bits |= INT_STATUS_FIFO_THS;
out:
	s->regs[0][R_INT_STATUS] |= bits;
	return bits;
}

/* ---- INT1 ---- */

static bool sim_int1_works(const struct icm_sim *s)
{
	return !(s->regs[0][R_INT_CONFIG1] & INT_CONFIG1_ASYNC_RESET);
}

/* Drives the pin from the logical state and INT1_POLARITY; counts active edges. */
static void sim_int1_drive(struct icm_sim *s, bool active)
{
	int high = (s->regs[0][R_INT_CONFIG] & INT_CONFIG_INT1_ACTIVE_HIGH) ? active : !active;

	if (active && !s->int1_active)
		int1_edges++;
	s->int1_active = active;
	spi_sim_gpio_set(&s->gpio, 0, high);
}

/* After a register write or an INT_STATUS read: the pin as the configuration says now. */
static void sim_int1_update(struct icm_sim *s)
{
	bool active;

	if (!sim_int1_works(s))
		active = false;
	else if (s->regs[0][R_INT_CONFIG] & INT_CONFIG_INT1_LATCHED)
		active = s->regs[0][R_INT_STATUS] & s->regs[0][R_INT_SOURCE0] & INT1_SOURCES;
	else
		active = s->int1_active && s->pulse_end_ns > 0; /* a pulse runs to its end */
	if (!active)
		s->pulse_end_ns = 0;
	sim_int1_drive(s, active);
}

/* The sample timer raised `bits` at now_ns. */
static void sim_int1_event(struct icm_sim *s, u8 bits, s64 now_ns)
{
	if (!(bits & s->regs[0][R_INT_SOURCE0] & INT1_SOURCES) || !sim_int1_works(s))
		return;
	if (s->regs[0][R_INT_CONFIG] & INT_CONFIG_INT1_LATCHED) {
		sim_int1_drive(s, true); /* already active: no new edge until INT_STATUS is read */
		return;
	}
	if (s->int1_active) /* the last pulse has not ended yet (the timer ran late) */
		sim_int1_drive(s, false);
	sim_int1_drive(s, true);
	s->pulse_end_ns = now_ns + (s->regs[0][R_INT_CONFIG1] & INT_CONFIG1_TPULSE_8US ? 8000 : 100000);
}

/* ---- grid, reset, registers ---- */

static void sim_export_grid(const struct icm_sim *s)
{
	WRITE_ONCE(grid_reset_ns, (long)s->reset_ns);
	WRITE_ONCE(grid_ppm, s->ppm);
	WRITE_ONCE(grid_t0_us, (long)s->t0_us);
	WRITE_ONCE(grid_k0, (unsigned long)s->k0);
	WRITE_ONCE(grid_period_us, (long)s->period_us);
}

/* A new ODR (or sensors switched on): the grid restarts at the next whole period from now. */
static void sim_restart_grid(struct icm_sim *s)
{
	s64 now_us = sim_device_us(s, ktime_get_ns());

	s->period_us = sim_period_us(s->regs[0][R_GYRO_CONFIG0]);
	s->k0 = s->next_k;
	s->t0_us = s->period_us > 0 ? now_us + s->period_us : now_us;
	s->rearm = true;
	sim_export_grid(s);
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
	s->ppm = clamp(READ_ONCE(clock_ppm), -100000, 100000);
	s->reset_ns = ktime_get_ns();
	s->next_k = 0;
	s->k0 = 0;
	s->t0_us = 0;
	s->period_us = sim_period_us(s->regs[0][R_GYRO_CONFIG0]);
	s->rearm = true;
	sim_export_grid(s);
	/* INT_CONFIG 0: INT1 active low, pulsed; the idle line goes high */
	s->pulse_end_ns = 0;
	sim_int1_drive(s, false);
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
		s->regs[0][R_INT_STATUS] = 0; /* clear on read: a latched INT1 de-asserts */
		sim_int1_update(s);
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
	if (addr == R_INT_CONFIG || addr == R_INT_CONFIG1 || addr == R_INT_SOURCE0)
		sim_int1_update(s);
}

/* ---- the sample timer ---- */

static enum hrtimer_restart sim_tick(struct hrtimer *t)
{
	struct icm_sim *s = container_of(t, struct icm_sim, timer);
	unsigned long flags;
	s64 now, next;
	u8 bits;

	spin_lock_irqsave(&s->lock, flags);
	now = ktime_get_ns();
	if (s->pulse_end_ns > 0 && now >= s->pulse_end_ns) {
		s->pulse_end_ns = 0;
		sim_int1_drive(s, false);
	}
	bits = sim_generate(s, now);
	if (bits)
		sim_int1_event(s, bits, now);
	next = s->period_us > 0 ? sim_instant_ns(s, s->next_k) : now + SIM_IDLE_NS;
	if (s->pulse_end_ns > 0 && s->pulse_end_ns < next)
		next = s->pulse_end_ns;
	spin_unlock_irqrestore(&s->lock, flags);
	hrtimer_set_expires(t, ns_to_ktime(next));
	return HRTIMER_RESTART;
}

static void sim_rearm(struct icm_sim *s)
{
	unsigned long flags;
	s64 next;

	hrtimer_cancel(&s->timer);
	spin_lock_irqsave(&s->lock, flags);
	s->rearm = false;
	next = s->period_us > 0 ? sim_instant_ns(s, s->next_k) : ktime_get_ns() + SIM_IDLE_NS;
	if (s->pulse_end_ns > 0 && s->pulse_end_ns < next)
		next = s->pulse_end_ns;
	spin_unlock_irqrestore(&s->lock, flags);
	hrtimer_start(&s->timer, ns_to_ktime(next), HRTIMER_MODE_ABS_HARD);
}

static int sim_transfer_one_message(struct spi_controller *ctlr, struct spi_message *msg)
{
	struct icm_sim *s = spi_controller_get_devdata(ctlr);
	struct spi_transfer *t;
	unsigned long flags;
	int status = 0;
	bool rearm;

	spin_lock_irqsave(&s->lock, flags);
	messages++;
	if (READ_ONCE(brownout)) {
		WRITE_ONCE(brownout, 0);
		sim_reset(s);
	}
	if (READ_ONCE(fail_messages) > 0) {
		WRITE_ONCE(fail_messages, READ_ONCE(fail_messages) - 1);
		status = -EIO;
		goto out;
	}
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
	rearm = s->rearm;
	spin_unlock_irqrestore(&s->lock, flags);
	if (rearm)
		sim_rearm(s);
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

static const char *const sim_line_names[1] = {"INT1"};

static int sim_probe(struct platform_device *pdev)
{
	struct spi_controller *ctlr;
	struct icm_sim *s;
	unsigned long flags;
	int ret;

	ctlr = devm_spi_alloc_master(&pdev->dev, sizeof(*s));
	if (!ctlr)
		return -ENOMEM;
	s = spi_controller_get_devdata(ctlr);
	spin_lock_init(&s->lock);
	hrtimer_init(&s->timer, CLOCK_MONOTONIC, HRTIMER_MODE_ABS_HARD);
	s->timer.function = sim_tick;
	/* INT1 (spi-sim-gpio.h) */
	ret = spi_sim_gpio_add(&pdev->dev, &s->gpio, "icm42688-sim", sim_line_names, 1);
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
	dev_info(&pdev->dev, "emulated ICM-42688-P on SPI bus %d, chip select 0; INT1 on %s\n", ctlr->bus_num,
		 s->gpio.gc.label);
	return 0;
}

static int sim_remove(struct platform_device *pdev)
{
	struct icm_sim *s = platform_get_drvdata(pdev);

	if (s)
		hrtimer_cancel(&s->timer);
	return 0;
}

static struct platform_driver sim_driver = {
	.probe = sim_probe,
	.remove = sim_remove,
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
MODULE_DESCRIPTION("Emulated ICM-42688-P IMU behind a virtual SPI controller with INT1 data ready, for spidev tests");
