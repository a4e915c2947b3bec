// The pure ADIS16448 stages: burst frame codec and its checks (CRC, all-0/all-1 words, DIAG_STAT
// SPI flag), temperature, the sample grid, configuration validation and the register table.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "vio/drivers/spi_imu/adis16448_burst.hpp"
#include "vio/drivers/spi_imu/adis16448_config.hpp"
#include "vio/drivers/spi_imu/adis16448_registers.hpp"

namespace {

using namespace vio::drivers;
namespace ar = vio::drivers::adis16448;

// The CRC written another way, as a reference: the bytes (low byte first per word) as one bit
// stream, LSB first, through a 16-bit register shifting right, feedback polynomial 0x1021.
std::uint16_t reference_crc(const std::array<std::uint16_t, 11>& w) {
  std::uint32_t reg = 0xFFFF;
  for (std::size_t i = 0; i < 11 * 16; ++i) {
    const std::uint16_t word = w[i / 16];
    const unsigned pos = static_cast<unsigned>(i % 16);
    // low byte bits 0..7 first, then the high byte's bits 8..15
    const unsigned bit = (word >> pos) & 1U;
    const unsigned fb = (reg & 1U) ^ bit;
    reg >>= 1;
    if (fb != 0) reg ^= 0x1021;
  }
  const auto c = static_cast<std::uint16_t>(~reg & 0xFFFF);
  return static_cast<std::uint16_t>(((c & 0xFF) << 8) | (c >> 8));
}

Adis16448RawFrame sample_frame() {
  Adis16448RawFrame f;
  f.diag_stat = ar::DIAG_NEW_MAG_BARO;
  f.gyro = {25, -25, 12345};
  f.accel = {-1200, 600, 1200};
  f.mag = {100, -200, 300};
  f.baro = 50650;
  f.temp = 0x0FFF;  // -1 LSB: 30.926 degC
  return f;
}

TEST(Adis16448Burst, RoundTripsWithAndWithoutCrc) {
  for (const bool crc : {true, false}) {
    std::array<std::uint8_t, ar::kBurstBytesMax> b{};
    const Adis16448RawFrame f = sample_frame();
    encode_adis16448_burst(f, crc, b);
    Adis16448RawFrame g;
    ASSERT_EQ(decode_adis16448_burst(std::span(b.data(), adis16448_burst_bytes(crc)), crc, g), Adis16448Frame::ok);
    EXPECT_EQ(g.diag_stat, f.diag_stat);
    EXPECT_EQ(g.gyro, f.gyro);
    EXPECT_EQ(g.accel, f.accel);
    EXPECT_EQ(g.mag, f.mag);
    EXPECT_EQ(g.baro, f.baro);
    EXPECT_EQ(g.temp, f.temp);
  }
  EXPECT_EQ(adis16448_burst_bytes(true), 28U);  // 0x3E00 + 13 words: PX4's 224-bit frame
  EXPECT_EQ(adis16448_burst_bytes(false), 26U);
}

TEST(Adis16448Burst, CrcMatchesAnIndependentFormulationAndCatchesEveryBitFlip) {
  const Adis16448RawFrame f = sample_frame();
  std::array<std::uint8_t, ar::kBurstBytesMax> b{};
  encode_adis16448_burst(f, true, b);
  std::array<std::uint16_t, 11> words{};
  for (std::size_t k = 0; k < 11; ++k) words[k] = static_cast<std::uint16_t>((b[4 + 2 * k] << 8) | b[5 + 2 * k]);
  EXPECT_EQ(adis16448_burst_crc(words), reference_crc(words));
  const auto crc_word = static_cast<std::uint16_t>((b[26] << 8) | b[27]);
  EXPECT_EQ(crc_word, reference_crc(words));
  // Any single bit flipped in XGYRO_OUT..TEMP_OUT or in the CRC word: bad_crc.
  for (std::size_t byte = 4; byte < 28; ++byte) {
    for (int bit = 0; bit < 8; ++bit) {
      auto c = b;
      c[byte] ^= static_cast<std::uint8_t>(1U << bit);
      Adis16448RawFrame g;
      ASSERT_EQ(decode_adis16448_burst(c, true, g), Adis16448Frame::bad_crc) << "byte " << byte << " bit " << bit;
    }
  }
  // DIAG_STAT is outside the CRC (the datasheet's CRC covers XGYRO_OUT..TEMP_OUT).
  auto c = b;
  c[3] ^= 0x01;
  Adis16448RawFrame g;
  EXPECT_EQ(decode_adis16448_burst(c, true, g), Adis16448Frame::ok);
  EXPECT_EQ(g.diag_stat, f.diag_stat ^ 0x01);
}

TEST(Adis16448Burst, NothingAnsweringAndSpiErrorsAreNamed) {
  std::array<std::uint8_t, ar::kBurstBytesMax> b{};
  Adis16448RawFrame g;
  EXPECT_EQ(decode_adis16448_burst(b, true, g), Adis16448Frame::all_zeros);
  EXPECT_EQ(decode_adis16448_burst(b, false, g), Adis16448Frame::all_zeros);
  b.fill(0xFF);
  EXPECT_EQ(decode_adis16448_burst(b, true, g), Adis16448Frame::all_ones);
  EXPECT_EQ(decode_adis16448_burst(b, false, g), Adis16448Frame::all_ones);
  EXPECT_EQ(decode_adis16448_burst(std::span(b.data(), 27), true, g), Adis16448Frame::truncated);
  EXPECT_EQ(decode_adis16448_burst(std::span(b.data(), 25), false, g), Adis16448Frame::truncated);
  // Without a CRC, DIAG_STAT bit 3 makes the frame suspect; with one, the CRC decides.
  Adis16448RawFrame f = sample_frame();
  f.diag_stat = ar::DIAG_SPI_FAIL;
  encode_adis16448_burst(f, false, b);
  EXPECT_EQ(decode_adis16448_burst(b, false, g), Adis16448Frame::spi_error);
  encode_adis16448_burst(f, true, b);
  EXPECT_EQ(decode_adis16448_burst(b, true, g), Adis16448Frame::ok);
}

TEST(Adis16448Burst, TemperatureIs12BitTwosComplementAround31C) {
  EXPECT_DOUBLE_EQ(adis16448_temperature_c(0), 31.0);
  EXPECT_NEAR(adis16448_temperature_c(0x0FFF), 31.0 - 0.07386, 1e-12);
  EXPECT_NEAR(adis16448_temperature_c(0x0800), 31.0 - 2048 * 0.07386, 1e-9);
  EXPECT_NEAR(adis16448_temperature_c(0x07FF), 31.0 + 2047 * 0.07386, 1e-9);
  EXPECT_NEAR(adis16448_temperature_c(0xF001), 31.0 + 0.07386, 1e-12);  // bits 15:12 ignored
}

TEST(Adis16448Config, SampleGridIsExact) {
  EXPECT_EQ(adis16448_sample_time_ns(0, 0), 0);
  EXPECT_EQ(adis16448_sample_time_ns(8192, 0), 10'000'000'000);  // 8192 samples at 819.2 Hz: 10 s
  EXPECT_EQ(adis16448_sample_time_ns(2048, 2), 10'000'000'000);
  EXPECT_EQ(adis16448_sample_time_ns(1, 2), 4'882'812);
  // No overflow over a year at 819.2 Hz.
  const std::int64_t year = 819LL * 3600 * 24 * 366;
  EXPECT_GT(adis16448_sample_time_ns(year, 0), 0);
  EXPECT_NEAR(static_cast<double>(adis16448_sample_time_ns(year, 0)), static_cast<double>(year) * 1e9 / 819.2, 1.0);
}

TEST(Adis16448Config, ValidateNamesTheFieldAndTheValuesAccepted) {
  auto message = [](const Adis16448Config& c) {
    try {
      validate(c);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  Adis16448Config c;
  EXPECT_EQ(message(c), "");
  c.gyro_range_dps = 2000;
  EXPECT_EQ(message(c), "Adis16448Config.gyro_range_dps: 2000 is not one of 1000 500 250");
  c = {};
  c.decimation_log2 = 7;
  EXPECT_NE(message(c).find("Adis16448Config.decimation_log2: 7"), std::string::npos);
  c = {};
  c.filter_log2 = 9;
  EXPECT_NE(message(c).find("Adis16448Config.filter_log2: 9"), std::string::npos);
  c = {};
  c.R_i_s = {1, 0, 0, 0, 1, 0, 0, 0, -1};
  EXPECT_NE(message(c).find("Adis16448Config.R_i_s"), std::string::npos);
  c = {};
  c.recheck_every_reads = 0;
  EXPECT_NE(message(c).find("recheck_every_reads"), std::string::npos);
}

TEST(Adis16448Config, RegisterTableCodesRateRangeFilterAndDataReady) {
  Adis16448Config c;  // D = 2 (204.8 Hz), +-1000 deg/s, no filter, CRC
  const auto t = adis16448_register_table(c);
  ASSERT_EQ(t.size(), 3U);
  EXPECT_STREQ(t[0].name, "SENS_AVG");
  EXPECT_EQ(apply(t[0], ar::SENS_AVG_RESET), 0x0400);
  EXPECT_STREQ(t[1].name, "SMPL_PRD");
  EXPECT_EQ(apply(t[1], ar::SMPL_PRD_RESET), 0x0201);
  EXPECT_STREQ(t[2].name, "MSC_CTRL");
  EXPECT_EQ(apply(t[2], ar::MSC_CTRL_RESET), 0x0016);
  for (const auto& r : t) {
    EXPECT_TRUE(matches(r, apply(r, 0x0000)));
    EXPECT_TRUE(matches(r, apply(r, 0xFFFF)));
  }
  // The reset values do not match this configuration: a brown-out is detectable.
  EXPECT_FALSE(matches(t[0], ar::SENS_AVG_RESET));
  EXPECT_FALSE(matches(t[1], ar::SMPL_PRD_RESET));
  EXPECT_FALSE(matches(t[2], ar::MSC_CTRL_RESET));
  EXPECT_EQ(describe_mismatch(t[2], 0x0006), "MSC_CTRL (0x34) reads 0x0006, expected bits 0x0016 set and 0x0C01 clear");

  c.gyro_range_dps = 250;
  c.filter_log2 = 3;
  c.decimation_log2 = 0;
  c.burst_crc = false;
  const auto u = adis16448_register_table(c);
  EXPECT_EQ(apply(u[0], 0xFFFF) & 0x0707, 0x0103);
  EXPECT_EQ(apply(u[1], 0xFFFF) & 0x1F01, 0x0001);
  EXPECT_EQ(apply(u[2], 0xFFFF) & 0x0C17, 0x0006);
}

TEST(Adis16448Config, ScalesFollowTheDatasheet) {
  EXPECT_NEAR(adis16448_gyro_rps_per_lsb(1000), 0.04 * std::numbers::pi / 180.0, 1e-15);
  EXPECT_NEAR(adis16448_gyro_rps_per_lsb(500), 0.02 * std::numbers::pi / 180.0, 1e-15);
  EXPECT_NEAR(adis16448_gyro_rps_per_lsb(250), 0.01 * std::numbers::pi / 180.0, 1e-15);
  EXPECT_NEAR(adis16448_accel_mps2_per_lsb(), 0.833e-3 * 9.80665, 1e-15);
}

}  // namespace
