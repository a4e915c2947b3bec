// ICM-42688 configuration: validation messages, the register table (DS-000347 section 14 codes),
// read-back checks, scales, the rest check, and the spidev error mapping.
#include <gtest/gtest.h>

#include <cerrno>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "vio/drivers/spi_imu/icm42688_config.hpp"
#include "vio/drivers/spi_imu/icm42688_registers.hpp"
#include "vio/drivers/spi_imu/imu_rest_check.hpp"
#include "vio/drivers/spi_imu/spi_device.hpp"

namespace {

using namespace vio::drivers;
namespace ir = vio::drivers::icm42688;

std::string message_of(const Icm42688Config& c) {
  try {
    validate(c);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

const Icm42688Register& find(const Icm42688RegisterTable& t, std::uint8_t reg) {
  for (const auto& r : t) {
    if (r.reg == reg) return r;
  }
  throw std::logic_error("register not in table");
}

TEST(Icm42688Config, DefaultsAreValid) { EXPECT_EQ(message_of({}), ""); }

TEST(Icm42688Config, RejectionsNameTheFieldAndTheChoices) {
  Icm42688Config c;
  c.odr_hz = 300;
  EXPECT_EQ(message_of(c), "Icm42688Config.odr_hz: 300 is not one of 8000 4000 2000 1000 500 200 100 50 25");
  c = {};
  c.gyro_fs_dps = 4000;
  EXPECT_EQ(message_of(c), "Icm42688Config.gyro_fs_dps: 4000 is not one of 2000 1000 500 250 125");
  c = {};
  c.accel_fs_g = 32;
  EXPECT_EQ(message_of(c), "Icm42688Config.accel_fs_g: 32 is not one of 16 8 4 2");
  c = {};
  c.R_i_s = {1, 0, 0, 0, 1, 0, 0, 0, -1};  // a reflection
  EXPECT_NE(message_of(c).find("R_i_s: not a rotation"), std::string::npos);
  c = {};
  c.recheck_every_reads = 0;
  EXPECT_NE(message_of(c).find("recheck_every_reads"), std::string::npos);
  c = {};
  c.clock.windows = 1;  // checked by the clock model itself, at construction
  EXPECT_EQ(message_of(c), "");
}

TEST(Icm42688Config, TableCodesFromTheDatasheet) {
  Icm42688Config c;  // 200 Hz, 2000 dps, 16 g
  auto t = icm42688_register_table(c, false);
  // GYRO_CONFIG0: FS_SEL 000 (2000 dps) << 5 | ODR 0111 (200 Hz); exact value.
  const auto& g = find(t, ir::GYRO_CONFIG0);
  EXPECT_EQ(g.set, 0x07);
  EXPECT_EQ(g.clear, 0xF8);
  EXPECT_EQ(find(t, ir::ACCEL_CONFIG0).set, 0x07);
  c.odr_hz = 1000;
  c.gyro_fs_dps = 250;
  c.accel_fs_g = 4;
  t = icm42688_register_table(c, false);
  EXPECT_EQ(find(t, ir::GYRO_CONFIG0).set, 0x66);   // 011 << 5 | 0110
  EXPECT_EQ(find(t, ir::ACCEL_CONFIG0).set, 0x46);  // 010 << 5 | 0110
  c.odr_hz = 500;
  EXPECT_EQ(find(icm42688_register_table(c, false), ir::GYRO_CONFIG0).set & 0x0F, 0x0F);
  // Power on is written last, after the rates.
  EXPECT_EQ(t.back().reg, ir::PWR_MGMT0);
  EXPECT_EQ(t.back().set, 0x0F);
  // FIFO: stop-on-full, packet 3 (accel, gyro, temperature, not hi-res), absolute 1 us stamps.
  EXPECT_EQ(find(t, ir::FIFO_CONFIG).set, ir::FIFO_CONFIG_MODE_STOP_ON_FULL);
  EXPECT_EQ(find(t, ir::FIFO_CONFIG1).set, 0x07);
  EXPECT_NE(find(t, ir::FIFO_CONFIG1).clear & ir::FIFO_CONFIG1_HIRES_EN, 0);
  EXPECT_EQ(find(t, ir::TMST_CONFIG).set, ir::TMST_CONFIG_TMST_EN);
  EXPECT_EQ(find(t, ir::TMST_CONFIG).clear, ir::TMST_CONFIG_DELTA_EN | ir::TMST_CONFIG_RES_16US);
}

TEST(Icm42688Config, DataReadyRoutesUiDrdyToInt1) {
  const auto with = icm42688_register_table({}, true);
  const auto without = icm42688_register_table({}, false);
  EXPECT_EQ(find(with, ir::INT_SOURCE0).set, ir::INT_SOURCE0_UI_DRDY_INT1_EN);
  EXPECT_EQ(find(without, ir::INT_SOURCE0).set, 0);
  EXPECT_NE(find(without, ir::INT_SOURCE0).clear & ir::INT_SOURCE0_UI_DRDY_INT1_EN, 0);
  // Pulsed, push-pull, active high: one rising edge per sample; INT_ASYNC_RESET cleared.
  EXPECT_EQ(find(with, ir::INT_CONFIG).set, 0x03);
  EXPECT_EQ(find(with, ir::INT_CONFIG).clear, ir::INT_CONFIG_INT1_LATCHED);
  EXPECT_EQ(find(with, ir::INT_CONFIG1).clear, ir::INT_CONFIG1_ASYNC_RESET);
}

TEST(Icm42688Config, ApplyKeepsUnnamedBitsAndMatchesChecksBoth) {
  const Icm42688Register r{0, ir::INTF_CONFIG1, 0x01, 0x06, "INTF_CONFIG1"};
  EXPECT_EQ(apply(r, 0x91), 0x91);  // reset value already right: bits 7 and 4 kept
  EXPECT_EQ(apply(r, 0x96), 0x91);
  EXPECT_TRUE(matches(r, 0x91));
  EXPECT_FALSE(matches(r, 0x90));  // set bit missing
  EXPECT_FALSE(matches(r, 0x95));  // clear bit present
  // Every register of the table matches what apply() writes over any old value.
  for (const auto& q : icm42688_register_table({}, true)) {
    for (int v = 0; v < 256; v += 17) EXPECT_TRUE(matches(q, apply(q, static_cast<std::uint8_t>(v)))) << q.name;
  }
}

TEST(Icm42688Config, MismatchTextNamesRegisterAndBits) {
  const auto t = icm42688_register_table({}, false);
  EXPECT_EQ(describe_mismatch(t.back(), 0x00),
            "PWR_MGMT0 (bank 0, 0x4E) reads 0x00, expected bits 0x0F set and 0x30 clear");
}

TEST(Icm42688Config, ScalesAreFullScaleOver32768) {
  EXPECT_NEAR(icm42688_gyro_rps_per_lsb(2000) * 32768.0, 2000.0 * std::numbers::pi / 180.0, 1e-12);
  EXPECT_NEAR(1.0 / icm42688_gyro_rps_per_lsb(2000) * std::numbers::pi / 180.0, 16.384, 1e-9);  // LSB per dps
  EXPECT_NEAR(icm42688_accel_mps2_per_lsb(16) * 2048.0, 9.80665, 1e-12);  // 2048 LSB/g at 16 g
  EXPECT_NEAR(icm42688_accel_mps2_per_lsb(2) * 16384.0, 9.80665, 1e-12);
}

vio::hal::ImuSample sample(double az, double gz) {
  vio::hal::ImuSample s;
  s.accel_mps2 = {0.0, 0.0, az};
  s.gyro_rps = {0.0, 0.0, gz};
  return s;
}

TEST(ImuRestCheck, PassesAtRestFailsOnDeadOrSpinningSensor) {
  ImuRestCheck ok(10, 1.5, 0.1);
  for (int k = 0; k < 9; ++k) ok.add(sample(9.8, 0.01));
  EXPECT_EQ(ok.report().result, RestCheckResult::pending);
  ok.add(sample(9.8, 0.01));
  EXPECT_EQ(ok.report().result, RestCheckResult::passed);
  EXPECT_NEAR(ok.report().accel_norm_mps2, 9.8, 1e-12);
  EXPECT_EQ(ok.report().samples, 10U);

  ImuRestCheck dead(10, 1.5, 0.1);
  for (int k = 0; k < 10; ++k) dead.add(sample(0.0, 0.0));
  EXPECT_EQ(dead.report().result, RestCheckResult::failed);
  ImuRestCheck wrong_scale(10, 1.5, 0.1);
  for (int k = 0; k < 10; ++k) wrong_scale.add(sample(19.6, 0.0));  // 16 g data read as 32 g
  EXPECT_EQ(wrong_scale.report().result, RestCheckResult::failed);
  ImuRestCheck spinning(10, 1.5, 0.1);
  for (int k = 0; k < 10; ++k) spinning.add(sample(9.8, 0.5));
  EXPECT_EQ(spinning.report().result, RestCheckResult::failed);
  EXPECT_EQ(ImuRestCheck(0, 1.5, 0.1).report().result, RestCheckResult::disabled);
}

TEST(Spidev, ErrnoMapping) {
  EXPECT_EQ(spidev_status_from_errno(ENODEV), vio::hal::IoStatus::no_device);
  EXPECT_EQ(spidev_status_from_errno(ESHUTDOWN), vio::hal::IoStatus::no_device);
  EXPECT_EQ(spidev_status_from_errno(EIO), vio::hal::IoStatus::io_error);
  EXPECT_EQ(spidev_status_from_errno(ETIMEDOUT), vio::hal::IoStatus::io_error);
}

TEST(Spidev, ErrorsNameTheNode) {
  SpidevConfig c;
  c.path = "/nonexistent/spidev9.9";
  try {
    SpidevDevice d(c);
    FAIL() << "opened a missing node";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "spidev /nonexistent/spidev9.9: open failed (ENOENT: No such file or directory)");
  }
  c.path = "/dev/null";  // opens, but it is not an SPI device: the mode ioctl is refused
  try {
    SpidevDevice d(c);
    FAIL() << "configured /dev/null as SPI";
  } catch (const std::runtime_error& e) {
    // The kernel says ENOTTY; qemu-user (the cross build's tests) does not forward SPI ioctls: ENOSYS.
    const std::string what = e.what();
    EXPECT_TRUE(what.rfind("spidev /dev/null: SPI_IOC_WR_MODE 3 refused (ENOTTY", 0) == 0 ||
                what.rfind("spidev /dev/null: SPI_IOC_WR_MODE 3 refused (ENOSYS", 0) == 0)
        << what;
  }
  c.mode = 4;
  EXPECT_THROW(SpidevDevice{c}, std::invalid_argument);
}

}  // namespace
