#pragma once
// Analog Devices ADIS16448 (ADIS16448AMLZ/BMLZ; EuRoC's IMU is a BMLZ) register map: the registers
// this driver uses, from the datasheet's "User Register Map", "Register Descriptions" and "Serial
// Peripheral Interface" sections (rev. D), cross-read with PX4's and Linux's (adis16400.c) drivers.
//
// SPI (datasheet "Serial Peripheral Interface"): mode 3 (CPOL = 1, CPHA = 1), 16-bit frames, MSB
// first, chip select raised between frames for at least tSTALL = 9 us; SCLK up to 2 MHz for
// register access, 1 MHz for a burst read. Registers are 16 bits at even addresses, each byte
// with its own address (low byte even, high byte odd).
//  - Read: DIN = 0 (R), address bits 14:8, bits 7:0 don't care; the register arrives on DOUT
//    during the *next* frame (reads pipeline: frame n+1 carries the answer to frame n).
//  - Write: DIN = 1 (W), address bits 14:8, data bits 7:0: one byte per frame.
//  - Burst: DIN = 0x3E00 (a read of GLOB_CMD), then chip select held low while 12 words
//    (13 with the CRC) are clocked out: DIAG_STAT, XGYRO..ZGYRO, XACCL..ZACCL, XMAGN..ZMAGN,
//    BARO_OUT, TEMP_OUT[, CRC-16].
#include <cstddef>
#include <cstdint>

namespace vio::drivers::adis16448 {

inline constexpr std::uint8_t kWriteFlag = 0x80;  // bit 15 of the frame = bit 7 of its first byte

// ---- Output registers (burst order) ----
inline constexpr std::uint8_t FLASH_CNT = 0x00;
inline constexpr std::uint8_t XGYRO_OUT = 0x04;  // 16-bit twos complement, 0.04 deg/s per LSB at +-1000 deg/s
inline constexpr std::uint8_t XACCL_OUT = 0x0A;  // 16-bit twos complement, 0.833 mg per LSB (+-18 g)
inline constexpr std::uint8_t XMAGN_OUT = 0x10;  // 16-bit twos complement, 142.9 ugauss per LSB
inline constexpr std::uint8_t BARO_OUT = 0x16;   // 16-bit unsigned, 0.02 mbar per LSB
inline constexpr std::uint8_t TEMP_OUT = 0x18;   // 12-bit twos complement, 0.07386 degC per LSB, 0 = 31 degC

// ---- Control ----
inline constexpr std::uint8_t GPIO_CTRL = 0x32;
inline constexpr std::uint8_t MSC_CTRL = 0x34;    // miscellaneous control
inline constexpr std::uint16_t MSC_CTRL_MEMORY_TEST = 1U << 11;  // self-clearing
inline constexpr std::uint16_t MSC_CTRL_SELF_TEST = 1U << 10;    // internal self-test, self-clearing
inline constexpr std::uint16_t MSC_CTRL_BURST_CRC = 1U << 4;     // CRC-16 word after TEMP_OUT in a burst (BMLZ)
inline constexpr std::uint16_t MSC_CTRL_DR_ENABLE = 1U << 2;     // data-ready output enabled
inline constexpr std::uint16_t MSC_CTRL_DR_ACTIVE_HIGH = 1U << 1;
inline constexpr std::uint16_t MSC_CTRL_DR_DIO2 = 1U << 0;       // 0: data ready on DIO1
inline constexpr std::uint16_t MSC_CTRL_RESET = 0x0006;          // DIO1, active high, enabled
inline constexpr std::uint8_t SMPL_PRD = 0x36;    // sample period
inline constexpr std::uint16_t SMPL_PRD_D_MASK = 0x1F00;         // bits 12:8 D: rate 819.2 / 2^D SPS
inline constexpr unsigned SMPL_PRD_D_SHIFT = 8;
inline constexpr std::uint16_t SMPL_PRD_INTERNAL_CLOCK = 1U << 0;  // 1: internal 819.2 SPS clock
inline constexpr std::uint16_t SMPL_PRD_RESET = 0x0001;
inline constexpr std::uint8_t SENS_AVG = 0x38;    // dynamic range and digital filter
inline constexpr std::uint16_t SENS_AVG_RANGE_MASK = 0x0700;     // bits 10:8: 100 +-1000, 010 +-500, 001 +-250 deg/s
inline constexpr unsigned SENS_AVG_RANGE_SHIFT = 8;
inline constexpr std::uint16_t SENS_AVG_FILTER_MASK = 0x0007;    // bits 2:0 B: Bartlett window of 2^B taps
inline constexpr std::uint16_t SENS_AVG_RESET = 0x0402;
inline constexpr std::uint8_t DIAG_STAT = 0x3C;   // status, error flags clear when read
inline constexpr std::uint16_t DIAG_ACCEL_SELF_TEST_FAIL = 0xE000;  // bits 15:13 Z, Y, X
inline constexpr std::uint16_t DIAG_GYRO_SELF_TEST_FAIL = 0x1C00;   // bits 12:10 Z, Y, X
inline constexpr std::uint16_t DIAG_NEW_MAG_BARO = 1U << 7;      // new XMAGN/BARO data in this burst
inline constexpr std::uint16_t DIAG_FLASH_CHECKSUM_FAIL = 1U << 6;
inline constexpr std::uint16_t DIAG_SELF_TEST_FAIL = 1U << 5;    // any self-test failure (see 15:10, 1:0)
inline constexpr std::uint16_t DIAG_OVERRANGE = 1U << 4;         // a sensor over its range
inline constexpr std::uint16_t DIAG_SPI_FAIL = 1U << 3;          // a frame with a clock count not a multiple of 16
inline constexpr std::uint16_t DIAG_FLASH_UPDATE_FAIL = 1U << 2;
inline constexpr std::uint16_t DIAG_BARO_TEST_FAIL = 1U << 1;
inline constexpr std::uint16_t DIAG_MAG_TEST_FAIL = 1U << 0;
inline constexpr std::uint8_t GLOB_CMD = 0x3E;    // commands (write-only); its read address starts a burst
inline constexpr std::uint16_t GLOB_CMD_SOFTWARE_RESET = 1U << 7;
inline constexpr std::uint16_t kBurstCommand = 0x3E00;

// ---- Identification ----
inline constexpr std::uint8_t LOT_ID1 = 0x52;
inline constexpr std::uint8_t LOT_ID2 = 0x54;
inline constexpr std::uint8_t PROD_ID = 0x56;
inline constexpr std::uint16_t kProdId = 0x4040;  // 16448 decimal
inline constexpr std::uint8_t SERIAL_NUM = 0x58;

// ---- Timing ("Specifications", "Timing Specifications") ----
inline constexpr std::uint32_t kStallUs = 9;               // tSTALL, chip select high between frames
inline constexpr std::uint32_t kMaxSclkHz = 2'000'000;     // register access
inline constexpr std::uint32_t kMaxBurstSclkHz = 1'000'000;  // burst read
inline constexpr std::int64_t kResetRecoveryNs = 90'000'000;   // software reset to first valid access
inline constexpr std::int64_t kSelfTestNs = 45'000'000;        // MSC_CTRL bit 10 run time (> 45 ms)

// Internal sample clock: 819.2 SPS, so a period of 2^D * 1e9 / 819.2 ns = 2^D * 78125000 / 64 ns.
inline constexpr double kInternalRateHz = 819.2;
inline constexpr std::int64_t kPeriodNumNs = 78'125'000;  // period_ns(D) = 2^D * kPeriodNumNs / kPeriodDen
inline constexpr std::int64_t kPeriodDen = 64;

// Burst frame: the command word, then the output words.
inline constexpr std::size_t kBurstWords = 12;              // DIAG_STAT .. TEMP_OUT
inline constexpr std::size_t kBurstWordsCrc = 13;           // + CRC-16
inline constexpr std::size_t kBurstBytesMax = 2 * (1 + kBurstWordsCrc);

// Scales ("Specifications" and the output register tables).
inline constexpr double kGyroDpsPerLsb1000 = 0.04;   // +-1000 deg/s; +-500: 0.02, +-250: 0.01
inline constexpr double kAccelMgPerLsb = 0.833;
inline constexpr double kMagUgaussPerLsb = 142.9;
inline constexpr double kBaroMbarPerLsb = 0.02;
inline constexpr double kTempDegCPerLsb = 0.07386;
inline constexpr double kTempOffsetDegC = 31.0;
inline constexpr double kAccelRangeG = 18.0;

}  // namespace vio::drivers::adis16448
