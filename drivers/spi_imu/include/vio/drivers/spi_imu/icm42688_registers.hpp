#pragma once
// TDK InvenSense ICM-42688-P register map: the registers this driver uses, with the sections of
// the datasheet DS-000347 (rev 1.2/1.6) they come from. Bank 0 unless noted; the bank is chosen by
// REG_BANK_SEL, which exists in every bank at 0x76 (section 14.1 "User bank 0 register map").
//
// SPI framing (section 9.4): the first byte is the register address with bit 7 set for a read;
// then data, one byte per register, the address incrementing after each byte except at FIFO_DATA,
// which a burst reads repeatedly. Mode 0 or 3, up to 24 MHz.
#include <cstddef>
#include <cstdint>

namespace vio::drivers::icm42688 {

inline constexpr std::uint8_t kReadFlag = 0x80;  // 9.4: R/W bit, 1 = read

// ---- Bank 0 (14.1) ----
inline constexpr std::uint8_t DEVICE_CONFIG = 0x11;  // 14.2
inline constexpr std::uint8_t DEVICE_CONFIG_SOFT_RESET = 0x01;  // bit 0; wait 1 ms after (14.2)
inline constexpr std::uint8_t INT_CONFIG = 0x14;      // 14.5
inline constexpr std::uint8_t INT_CONFIG_INT1_LATCHED = 0x04;     // bit 2 INT1_MODE
inline constexpr std::uint8_t INT_CONFIG_INT1_PUSH_PULL = 0x02;   // bit 1 INT1_DRIVE_CIRCUIT
inline constexpr std::uint8_t INT_CONFIG_INT1_ACTIVE_HIGH = 0x01; // bit 0 INT1_POLARITY
inline constexpr std::uint8_t FIFO_CONFIG = 0x16;     // 14.6: bits 7:6 FIFO_MODE
inline constexpr std::uint8_t FIFO_CONFIG_MODE_BYPASS = 0x00;
inline constexpr std::uint8_t FIFO_CONFIG_MODE_STREAM = 0x40;        // stream-to-FIFO
inline constexpr std::uint8_t FIFO_CONFIG_MODE_STOP_ON_FULL = 0x80;  // keeps the oldest samples
inline constexpr std::uint8_t INT_STATUS = 0x2D;      // 14.15
inline constexpr std::uint8_t INT_STATUS_DATA_RDY = 0x08;
inline constexpr std::uint8_t INT_STATUS_FIFO_FULL = 0x02;
inline constexpr std::uint8_t FIFO_COUNTH = 0x2E;     // 14.16: byte count, big-endian (INTF_CONFIG0)
inline constexpr std::uint8_t FIFO_COUNTL = 0x2F;     // 14.17
inline constexpr std::uint8_t FIFO_DATA = 0x30;       // 14.18
inline constexpr std::uint8_t SIGNAL_PATH_RESET = 0x4B;  // 14.26
inline constexpr std::uint8_t SIGNAL_PATH_RESET_FIFO_FLUSH = 0x02;  // bit 1
inline constexpr std::uint8_t INTF_CONFIG0 = 0x4C;    // 14.27
inline constexpr std::uint8_t INTF_CONFIG0_FIFO_COUNT_ENDIAN_BIG = 0x20;   // bit 5
inline constexpr std::uint8_t INTF_CONFIG0_SENSOR_DATA_ENDIAN_BIG = 0x10;  // bit 4
inline constexpr std::uint8_t INTF_CONFIG0_UI_SIFS_DISABLE_I2C = 0x03;     // bits 1:0 = 11
inline constexpr std::uint8_t INTF_CONFIG1 = 0x4D;    // 14.28: bits 1:0 CLKSEL
inline constexpr std::uint8_t INTF_CONFIG1_CLKSEL_PLL = 0x01;  // PLL when available, else RC
inline constexpr std::uint8_t PWR_MGMT0 = 0x4E;       // 14.29; no register write for 200 us after
inline constexpr std::uint8_t PWR_MGMT0_GYRO_LN = 0x0C;   // bits 3:2 = 11 low-noise
inline constexpr std::uint8_t PWR_MGMT0_ACCEL_LN = 0x03;  // bits 1:0 = 11 low-noise
inline constexpr std::uint8_t GYRO_CONFIG0 = 0x4F;    // 14.30: bits 7:5 GYRO_FS_SEL, 3:0 GYRO_ODR
inline constexpr std::uint8_t ACCEL_CONFIG0 = 0x50;   // 14.31: bits 7:5 ACCEL_FS_SEL, 3:0 ACCEL_ODR
inline constexpr std::uint8_t TMST_CONFIG = 0x54;     // 14.35
inline constexpr std::uint8_t TMST_CONFIG_TMST_EN = 0x01;      // bit 0: time stamps in packets
inline constexpr std::uint8_t TMST_CONFIG_DELTA_EN = 0x04;     // bit 2: delta instead of absolute
inline constexpr std::uint8_t TMST_CONFIG_RES_16US = 0x08;     // bit 3: 16 us instead of 1 us
inline constexpr std::uint8_t TMST_CONFIG_TO_REGS_EN = 0x10;   // bit 4
inline constexpr std::uint8_t FIFO_CONFIG1 = 0x5F;    // 14.39
inline constexpr std::uint8_t FIFO_CONFIG1_HIRES_EN = 0x10;  // bit 4: packet 4 (20 bytes) when set
inline constexpr std::uint8_t FIFO_CONFIG1_TEMP_EN = 0x04;   // bit 2
inline constexpr std::uint8_t FIFO_CONFIG1_GYRO_EN = 0x02;   // bit 1
inline constexpr std::uint8_t FIFO_CONFIG1_ACCEL_EN = 0x01;  // bit 0
inline constexpr std::uint8_t INT_CONFIG1 = 0x64;     // 14.43
inline constexpr std::uint8_t INT_CONFIG1_ASYNC_RESET = 0x10;  // bit 4: must be 0 (14.43 note)
inline constexpr std::uint8_t INT_SOURCE0 = 0x65;     // 14.44
inline constexpr std::uint8_t INT_SOURCE0_UI_DRDY_INT1_EN = 0x08;  // bit 3: data ready on INT1
inline constexpr std::uint8_t INT_SOURCE0_FIFO_FULL_INT1_EN = 0x02;
inline constexpr std::uint8_t SELF_TEST_CONFIG = 0x70;  // 14.50
inline constexpr std::uint8_t WHO_AM_I = 0x75;        // 14.51
inline constexpr std::uint8_t kWhoAmIValue = 0x47;    // ICM-42688-P
inline constexpr std::uint8_t REG_BANK_SEL = 0x76;    // 14.52: bits 2:0, every bank

// ---- Bank 1 (14.53...) ----
inline constexpr std::uint8_t B1_XG_ST_DATA = 0x5F;  // factory gyro self-test codes X, Y, Z
// ---- Bank 2 ----
inline constexpr std::uint8_t B2_XA_ST_DATA = 0x3B;  // factory accel self-test codes X, Y, Z

// ODR codes of GYRO_CONFIG0/ACCEL_CONFIG0 bits 3:0 (14.30/14.31). Only those with a period under
// the 65.536 ms wrap of the 1 us FIFO time stamp (so consecutive packets unwrap unambiguously).
struct OdrCode {
  std::uint32_t hz;
  std::uint8_t code;
};
inline constexpr OdrCode kOdrCodes[] = {{8000, 0x03}, {4000, 0x04}, {2000, 0x05}, {1000, 0x06},
                                        {500, 0x0F},  {200, 0x07},  {100, 0x08},  {50, 0x09},
                                        {25, 0x0A}};

// Full-scale codes (bits 7:5). GYRO_FS_SEL n: +-2000/2^n dps; ACCEL_FS_SEL n: +-16/2^n g.
inline constexpr std::uint32_t kGyroFsDps[] = {2000, 1000, 500, 250, 125};  // n = 0..4 (5..7: 62.5..)
inline constexpr std::uint32_t kAccelFsG[] = {16, 8, 4, 2};                 // n = 0..3

// FIFO (section 6.1 "FIFO packet structure" and 14.18): 2 KiB; packet 3 = header, accel X/Y/Z,
// gyro X/Y/Z (16-bit, big-endian with SENSOR_DATA_ENDIAN=1), temperature (8-bit), 16-bit time stamp.
inline constexpr std::size_t kFifoBytes = 2048;
inline constexpr std::size_t kPacket3Bytes = 16;
inline constexpr std::size_t kFifoPackets = kFifoBytes / kPacket3Bytes;

// FIFO header byte (6.1).
inline constexpr std::uint8_t FIFO_HEADER_MSG = 0x80;      // 1: FIFO empty (byte reads 0xFF)
inline constexpr std::uint8_t FIFO_HEADER_ACCEL = 0x40;
inline constexpr std::uint8_t FIFO_HEADER_GYRO = 0x20;
inline constexpr std::uint8_t FIFO_HEADER_20 = 0x10;       // 20-bit packet 4
inline constexpr std::uint8_t FIFO_HEADER_TMST_MASK = 0x0C;  // bits 3:2
inline constexpr std::uint8_t FIFO_HEADER_TMST_ODR = 0x08;   // 10: packet has the ODR time stamp
inline constexpr std::uint8_t FIFO_HEADER_ODR_ACCEL = 0x02;  // accel ODR changed at this packet
inline constexpr std::uint8_t FIFO_HEADER_ODR_GYRO = 0x01;
// A sensor value of -32768 marks invalid data (6.1: e.g. a sensor just switched on).
inline constexpr std::int16_t kInvalidSample = -32768;
// FIFO temperature (8-bit, 6.1 and 14.1 TEMP_DATA): T_degC = raw / 2.07 + 25.
inline constexpr double kFifoTempLsbPerDegC = 2.07;
inline constexpr double kTempOffsetDegC = 25.0;

}  // namespace vio::drivers::icm42688
