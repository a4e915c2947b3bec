// Runs in the qemu guest (run-guest.sh), not on the host: Icm42688 over the real spidev driver
// against the project's emulated ICM-42688-P (kmod/spi-icm42688-sim.c, a virtual SPI controller).
// The chip's pattern: accel (0, 0, +1 g), gyro x +16 LSB, gyro z round(8192 sin(2 pi k / 50)) at
// 2000 dps, temperature byte 10; its clock runs clock_ppm fast. No data-ready line is emulated:
// the driver polls FIFO_COUNT (its poll mode).
#include <dirent.h>
#include <gtest/gtest.h>
#include <time.h>

#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <numbers>
#include <string>
#include <thread>
#include <vector>

#include "vio/drivers/spi_imu/icm42688.hpp"
#include "vio/drivers/spi_imu/icm42688_registers.hpp"
#include "vio/rt/alloc_guard.hpp"
#include "vio/rt/clock.hpp"

namespace {

using namespace vio::drivers;
using vio::hal::ImuSample;
using vio::hal::IoStatus;
namespace ir = vio::drivers::icm42688;

constexpr std::int64_t ms = 1'000'000;
const std::string kParams = "/sys/module/spi_icm42688_sim/parameters/";

std::string spidev_node() {
  std::string found;
  if (DIR* d = opendir("/dev")) {
    while (const dirent* e = readdir(d)) {
      const std::string n = e->d_name;
      if (n.rfind("spidev", 0) == 0) found = "/dev/" + n;
    }
    closedir(d);
  }
  return found;
}

void set_param(const std::string& name, const std::string& value) {
  std::ofstream f(kParams + name);
  ASSERT_TRUE(f) << "cannot open " << kParams << name << " (module not loaded?)";
  f << value;
}

long get_param(const std::string& name) {
  std::ifstream f(kParams + name);
  long v = -1;
  f >> v;
  return v;
}

class SpiImuHil : public ::testing::Test {
 protected:
  void SetUp() override {
    node_ = spidev_node();
    ASSERT_FALSE(node_.empty()) << "no /dev/spidev*: spi-icm42688-sim not loaded";
    set_param("clock_ppm", "500");
    set_param("who_am_i", "71");
    set_param("fail_messages", "0");
  }
  std::unique_ptr<Icm42688> make(Icm42688Config c = {}) {
    SpidevConfig s;
    s.path = node_;
    return std::make_unique<Icm42688>(c, std::make_unique<SpidevDevice>(s));
  }
  // Reads until `want` samples arrived (or, want 0, for max_ns); gives up after max_ns of
  // CLOCK_MONOTONIC. Counts, not durations, are asserted: under emulation on a loaded host the
  // guest's vCPU can stall for hundreds of ms while its clock runs on, and the chip emulation's
  // clock with it. Checks every stamp lies in the past of the read's return.
  std::vector<ImuSample> run(Icm42688& imu, std::size_t want, std::int64_t max_ns,
                             std::vector<IoStatus>* statuses = nullptr) {
    std::vector<ImuSample> all;
    std::array<ImuSample, 64> out{};
    const std::int64_t end = vio::rt::monotonic_now_ns() + max_ns;
    while (vio::rt::monotonic_now_ns() < end && (want == 0 || all.size() < want)) {
      std::size_t n = 0;
      const IoStatus st = imu.read(out, n, 20 * ms);
      const std::int64_t now = vio::rt::monotonic_now_ns();
      if (statuses != nullptr) statuses->push_back(st);
      for (std::size_t k = 0; k < n; ++k) {
        // Not in the future, but for the clock model's error: its drift comes from the lowest
        // read latency per 0.5 s window, which jitters by 0.1-0.3 ms under TCG on a loaded
        // host, so over the first seconds the slope is a few hundred ppm off and stamps
        // extrapolated a few seconds can run ~1 ms ahead (on the host, with exact latencies,
        // the same code is within 0.3 ms: tests/drivers/icm42688_test.cpp). Not staler than the FIFO.
        max_ahead_ns_ = std::max(max_ahead_ns_, out[k].t_ns - now);
        EXPECT_LE(out[k].t_ns, now + 3 * ms);
        EXPECT_GE(out[k].t_ns, now - 2000 * ms);
        all.push_back(out[k]);
        delivered_.push_back(out[k]);
      }
    }
    return all;
  }
  // Every sample lost shows as a seq gap, and the driver's dropped is their sum (a vCPU stall of
  // the guest longer than the FIFO, 640 ms, can lose samples in any case; they must be counted).
  static std::uint64_t gaps(const std::vector<ImuSample>& s) {
    std::uint64_t g = 0;
    for (std::size_t k = 1; k < s.size(); ++k) g += s[k].seq - s[k - 1].seq - 1;
    return g;
  }
  void expect_loss_accounted(const Icm42688& imu) {
    for (std::size_t k = 1; k < delivered_.size(); ++k) ASSERT_GT(delivered_[k].seq, delivered_[k - 1].seq);
    const auto st = imu.detailed_stats();
    EXPECT_EQ(st.hal.dropped, gaps(delivered_));
    if (st.hal.dropped > 0) {
      EXPECT_GT(st.fifo_overflows, 0U) << "samples lost without an overflow";
    }
  }
  std::string node_;
  std::vector<ImuSample> delivered_;
  std::int64_t max_ahead_ns_ = INT64_MIN;
};

TEST_F(SpiImuHil, WhoAmIAndConfigurationReadBack) {
  SpidevConfig s;
  s.path = node_;
  SpidevDevice raw(s);
  std::array<std::uint8_t, 2> tx{ir::WHO_AM_I | ir::kReadFlag, 0}, rx{};
  ASSERT_EQ(raw.transfer(tx, rx), IoStatus::ok);
  EXPECT_EQ(rx[1], ir::kWhoAmIValue);
  auto imu = make();
  ASSERT_EQ(imu->start(), IoStatus::ok) << imu->last_error();
  // Read the table back through a second handle on the same node, as a bus analyser would.
  for (const auto& r : imu->register_table()) {
    std::array<std::uint8_t, 2> t2{static_cast<std::uint8_t>(r.reg | ir::kReadFlag), 0}, r2{};
    ASSERT_EQ(raw.transfer(t2, r2), IoStatus::ok);
    EXPECT_TRUE(matches(r, r2[1])) << describe_mismatch(r, r2[1]);
  }
  std::printf("%s: WHO_AM_I 0x%02X, %zu registers read back\n", node_.c_str(), rx[1], imu->register_table().size());
}

TEST_F(SpiImuHil, TwoSecondsAt200HzMatchThePattern) {
  auto imu = make();
  ASSERT_EQ(imu->start(), IoStatus::ok) << imu->last_error();
  const auto s = run(*imu, 600, 15000 * ms);  // 3 s at 200 Hz
  ASSERT_GE(s.size(), 600U);
  const double g_lsb = icm42688_gyro_rps_per_lsb(2000);
  std::size_t phase = 50;
  for (std::size_t j = 0; j < 50 && phase == 50; ++j) {
    if (std::lround(s[0].gyro_rps[2] / g_lsb) == std::lround(8192.0 * std::sin(2.0 * std::numbers::pi * static_cast<double>(j) / 50.0)) &&
        std::lround(s[1].gyro_rps[2] / g_lsb) == std::lround(8192.0 * std::sin(2.0 * std::numbers::pi * static_cast<double>((j + 1) % 50) / 50.0))) {
      phase = j;
    }
  }
  ASSERT_LT(phase, 50U) << "gyro z of the first samples is not on the sine";
  std::size_t spacing_ok = 0, spacing_n = 0;
  double worst_step = 0.0;
  const double period_ns = 5e6 / (1.0 + 500e-6);  // the chip's clock runs 500 ppm fast
  for (std::size_t k = 0; k < s.size(); ++k) {
    // seq and the chip's sample number advance together, also across a loss: the value of every
    // sample is the pattern's at its seq (so none is repeated, shifted or mixed up).
    const std::uint64_t j = phase + (s[k].seq - s[0].seq);
    ASSERT_NEAR(s[k].accel_mps2[2], 9.80665, 1e-9);
    ASSERT_NEAR(s[k].gyro_rps[0], 16 * g_lsb, 1e-12);
    const double want = std::round(8192.0 * std::sin(2.0 * std::numbers::pi * static_cast<double>(j % 50) / 50.0)) * g_lsb;
    ASSERT_NEAR(s[k].gyro_rps[2], want, 1e-9) << "sample " << k;
    ASSERT_NEAR(s[k].temperature_c, 25.0 + 10.0 / 2.07, 1e-4);
    if (k == 0) continue;
    ASSERT_GT(s[k].t_ns, s[k - 1].t_ns);
    if (s[k].t_ns > s[0].t_ns + 1500 * ms) {  // after the clock model's warm-up
      const double step = static_cast<double>(s[k].t_ns - s[k - 1].t_ns) / static_cast<double>(s[k].seq - s[k - 1].seq);
      ++spacing_n;
      spacing_ok += std::abs(step - period_ns) < 20e3 ? 1 : 0;
      worst_step = std::max(worst_step, std::abs(step - period_ns));
    }
  }
  ASSERT_GT(spacing_n, 250U);
  EXPECT_GE(static_cast<double>(spacing_ok), 0.95 * static_cast<double>(spacing_n));
  EXPECT_LT(worst_step, 1e6);
  expect_loss_accounted(*imu);
  const auto st = imu->detailed_stats();
  EXPECT_EQ(st.hal.rejected, 0U);
  EXPECT_EQ(st.rest.result, RestCheckResult::passed);
  ASSERT_TRUE(st.drift_valid);
  EXPECT_NEAR(st.drift_ppm, -500.0, 200.0);
  const double mean_ns = static_cast<double>(s.back().t_ns - s.front().t_ns) / static_cast<double>(s.size() - 1);
  std::printf("%zu samples (3 s at 200 Hz), seq %llu..%llu, mean spacing %.2f us (chip: %.2f us), %zu/%zu steps within 20 us of it "
              "(worst %.1f us), drift %.0f ppm (chip: -500), rest |a| %.4f |w| %.4f, %llu FIFO polls empty, %llu lost "
              "(guest stalls), newest stamp vs read return %+.3f ms\n",
              s.size(), static_cast<unsigned long long>(s.front().seq), static_cast<unsigned long long>(s.back().seq),
              mean_ns / 1e3, period_ns / 1e3, spacing_ok, spacing_n, worst_step / 1e3, st.drift_ppm, st.rest.accel_norm_mps2,
              st.rest.gyro_norm_rps, static_cast<unsigned long long>(st.empty_reads),
              static_cast<unsigned long long>(st.hal.dropped), static_cast<double>(max_ahead_ns_) / 1e6);
}

TEST_F(SpiImuHil, OverflowIsCountedAndStreamingRecovers) {
  auto imu = make();
  ASSERT_EQ(imu->start(), IoStatus::ok) << imu->last_error();
  const auto before = run(*imu, 300, 10000 * ms);
  ASSERT_FALSE(before.empty());
  const long lost0 = get_param("samples_lost");
  vio::rt::sleep_for_ns(1500 * ms);  // the reader stalls: 300 samples, the FIFO holds 128
  std::array<ImuSample, 256> out{};
  std::size_t n = 0;
  const std::uint64_t overflows0 = imu->detailed_stats().fifo_overflows;
  ASSERT_EQ(imu->read(out, n, 0), IoStatus::ok);
  const long lost = get_param("samples_lost") - lost0;  // complete: the read flushed the FIFO
  EXPECT_EQ(n, ir::kFifoPackets);
  EXPECT_EQ(out[0].seq, before.back().seq + 1);
  EXPECT_EQ(imu->detailed_stats().fifo_overflows, overflows0 + 1);
  for (std::size_t k = 0; k < n; ++k) delivered_.push_back(out[k]);
  const auto after = run(*imu, 200, 10000 * ms);
  ASSERT_GE(after.size(), 200U);
  const std::uint64_t gap = after.front().seq - out[n - 1].seq - 1;
  // What the chip lost while full, plus what arrived between FIFO_COUNT and the flush (0-2).
  EXPECT_GE(static_cast<long>(gap), lost);
  EXPECT_LE(static_cast<long>(gap), lost + 3);
  EXPECT_GT(gap, 150U);  // 1.5 s at 200 Hz = 300, 128 kept
  EXPECT_GT(after.front().t_ns, out[n - 1].t_ns);
  EXPECT_NEAR(static_cast<double>(after.front().t_ns - out[n - 1].t_ns), static_cast<double>(gap + 1) * 5e6, 3e6);
  expect_loss_accounted(*imu);
  const auto st = imu->detailed_stats();
  std::printf("stall 1.5 s: kept %zu, chip lost %ld, seq gap %llu; dropped %llu = all gaps, then %zu samples (%llu gaps), "
              "newest stamp vs read return %+.3f ms\n",
              n, lost, static_cast<unsigned long long>(gap), static_cast<unsigned long long>(st.hal.dropped),
              after.size(), static_cast<unsigned long long>(gaps(after)), static_cast<double>(max_ahead_ns_) / 1e6);
}

TEST_F(SpiImuHil, FailedTransfersThenRecovery) {
  auto imu = make();
  ASSERT_EQ(imu->start(), IoStatus::ok) << imu->last_error();
  const auto s1 = run(*imu, 100, 10000 * ms);
  set_param("fail_messages", "3");  // spidev's ioctl fails with EIO three times
  std::vector<IoStatus> statuses;
  const auto s2 = run(*imu, 200, 10000 * ms, &statuses);
  const auto st0 = imu->detailed_stats();
  std::size_t oks = 0, timeouts = 0;
  for (const IoStatus x : statuses) {
    oks += x == IoStatus::ok ? 1 : 0;
    timeouts += x == IoStatus::timeout ? 1 : 0;
  }
  std::printf("after 3 EIO: %zu samples, %zu reads (%zu ok, %zu timeout), seq %llu..%llu, dropped %llu rejected %llu "
              "(non-increasing %llu), empty polls %llu\n",
              s2.size(), statuses.size(), oks, timeouts,
              static_cast<unsigned long long>(s2.empty() ? 0 : s2.front().seq),
              static_cast<unsigned long long>(s2.empty() ? 0 : s2.back().seq),
              static_cast<unsigned long long>(st0.hal.dropped), static_cast<unsigned long long>(st0.hal.rejected),
              static_cast<unsigned long long>(st0.non_increasing), static_cast<unsigned long long>(st0.empty_reads));
  ASSERT_GE(statuses.size(), 3U);
  EXPECT_EQ(statuses[0], IoStatus::io_error);
  EXPECT_EQ(statuses[2], IoStatus::io_error);
  ASSERT_GE(s2.size(), 200U);
  expect_loss_accounted(*imu);
  EXPECT_GT(s2.front().t_ns, s1.back().t_ns);
  EXPECT_GT(s2.front().seq, s1.back().seq);
  const auto st = imu->detailed_stats();
  EXPECT_EQ(st.hal.read_errors, 3U);
  EXPECT_EQ(st.reinits, 1U);
  std::printf("3 EIO -> read_errors %llu, reinits %llu, %zu samples after\n",
              static_cast<unsigned long long>(st.hal.read_errors), static_cast<unsigned long long>(st.reinits), s2.size());
}

TEST_F(SpiImuHil, ChipResetBehindOurBackIsRewritten) {
  auto imu = make();
  ASSERT_EQ(imu->start(), IoStatus::ok) << imu->last_error();
  const auto s1 = run(*imu, 100, 10000 * ms);
  set_param("brownout", "1");
  // The brown-out switched the sensors off: samples stop until the re-check finds it.
  const auto s = run(*imu, 300, 10000 * ms);
  const auto st = imu->detailed_stats();
  EXPECT_GE(st.config_rewrites, 3U);
  EXPECT_EQ(st.reinits, 1U);
  ASSERT_GE(s.size(), 300U);
  EXPECT_GT(s.front().seq, s1.back().seq);
  // Samples come back only once the rewrite switched the sensors on again; from then on the
  // stream is whole: every loss counted, 5 ms per seq step.
  expect_loss_accounted(*imu);
  for (std::size_t k = 1; k < s.size(); ++k) ASSERT_GT(s[k].t_ns, s[k - 1].t_ns);
  const double mean_ns = static_cast<double>(s.back().t_ns - s[100].t_ns) / static_cast<double>(s.back().seq - s[100].seq);
  EXPECT_NEAR(mean_ns, 5e6, 0.1e6);
  std::printf("brownout: %llu registers rewritten, then %zu samples, mean spacing per seq step after the first 100 %.1f us\n",
              static_cast<unsigned long long>(st.config_rewrites), s.size(), mean_ns / 1e3);
}

TEST_F(SpiImuHil, WrongWhoAmIIsReportedWithTheNode) {
  set_param("who_am_i", "104");  // 0x68
  auto imu = make();
  EXPECT_EQ(imu->start(), IoStatus::no_device);
  EXPECT_EQ(std::string(imu->last_error()),
            "ICM-42688 on " + node_ + ": WHO_AM_I (0x75) read 0x68, expected 0x47 (another chip on this chip select?)");
  set_param("who_am_i", "71");
  EXPECT_EQ(imu->start(), IoStatus::ok);
}

TEST_F(SpiImuHil, ReadAllocatesNothingOnSpidev) {
  auto imu = make();
  ASSERT_EQ(imu->start(), IoStatus::ok);
  (void)run(*imu, 60, 10000 * ms);
  std::array<ImuSample, 64> out{};
  std::size_t allocations = 0, got = 0;
  for (int k = 0; k < 100; ++k) {
    std::size_t n = 0;
    vio::rt::AllocGuard guard;
    const IoStatus st = imu->read(out, n, 20 * ms);
    allocations += guard.allocations();
    got += st == IoStatus::ok ? n : 0;
  }
  EXPECT_EQ(allocations, 0U);
  EXPECT_GT(got, 50U);
}

}  // namespace
