// Runs in the qemu guest (run-guest.sh), not on the host: Icm42688 over the real spidev driver
// against the project's emulated ICM-42688-P (kmod/spi-icm42688-sim.c, a virtual SPI controller).
// The chip's pattern: accel (0, 0, +1 g), gyro x +16 LSB, gyro z round(8192 sin(2 pi k / 50)) at
// 2000 dps, temperature byte 10; its clock runs clock_ppm fast. The first cases poll FIFO_COUNT
// (the driver's poll mode); the DataReady cases give the driver the chip's INT1, which the module
// exposes as the line of its GPIO chip "icm42688-sim" and pulses from the same sample timer that
// fills the FIFO, read through the real gpiolib character device (GpiodEdges).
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

#include "vio/drivers/gpiod/gpiod_edges.hpp"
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
    mark_started();
  }
  std::unique_ptr<Icm42688> make(Icm42688Config c = {}) {
    SpidevConfig s;
    s.path = node_;
    return std::make_unique<Icm42688>(c, std::make_unique<SpidevDevice>(s));
  }
  // The driver as a board wires it with INT1 (as firmware's live_sources does for
  // sensors.imu.data_ready): the module's GPIO chip found by label, line 0.
  static GpiodEdgesConfig int1_line() {
    GpiodEdgesConfig g;
    g.chip = "icm42688-sim";
    g.lines = {0};
    g.consumer = "icm42688-int1";
    return g;
  }
  std::unique_ptr<Icm42688> make_with_data_ready(Icm42688Config c = {}) {
    Icm42688DeviceConfig d;
    d.spi.path = node_;
    d.data_ready = int1_line();
    d.imu = c;
    return open_icm42688(d);
  }
  // Restarts the guest-load figures (the chip's count of sample-timer firings more than a quarter
  // period late, and the worst lateness).
  void mark_started() {
    set_param("max_late_ns", "0");
    fires0_ = get_param("late_fires");
    lost0_ = get_param("samples_lost");
  }
  // The guest kept up since mark_started(): every sample timer firing (FIFO write and INT1 edge
  // together) within a quarter period of its instant, nothing lost by the chip, no FIFO overflow
  // seen by the driver. Only then are the strict timing checks asserted; always printed.
  bool kept_up(const Icm42688Stats& st) const {
    return get_param("late_fires") == fires0_ && get_param("samples_lost") == lost0_ && st.fifo_overflows == 0;
  }
  void report_load(const char* what, const Icm42688Stats& st) const {
    std::printf("%s: guest %s (timer firings > 1/4 period late %ld, latest %.2f ms; chip lost %ld; FIFO overflows %llu)\n",
                what, kept_up(st) ? "kept up" : "DID NOT keep up: timing only reported", get_param("late_fires") - fires0_,
                static_cast<double>(get_param("max_late_ns")) / 1e6, get_param("samples_lost") - lost0_,
                static_cast<unsigned long long>(st.fifo_overflows));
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
        if (assert_not_ahead_) {
          EXPECT_LE(out[k].t_ns, now + 3 * ms);
        }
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
  long fires0_ = 0, lost0_ = 0;
  // run() asserts no stamp more than 3 ms ahead of its read; a data-ready case that asserts its
  // timing only when the guest kept up turns it off and checks max_ahead_ns_ itself.
  bool assert_not_ahead_ = true;
};

// The chip's grid on CLOCK_MONOTONIC (module parameters): the true instant of chip sample k, and
// the sample whose instant is nearest to a stamp.
struct ChipGrid {
  long reset_ns = 0, t0_us = 0, period_us = 0, ppm = 0;
  std::uint64_t k0 = 0;
  static ChipGrid read() {
    ChipGrid g;
    g.reset_ns = get_param("grid_reset_ns");
    g.ppm = get_param("grid_ppm");
    g.t0_us = get_param("grid_t0_us");
    g.k0 = static_cast<std::uint64_t>(get_param("grid_k0"));
    g.period_us = get_param("grid_period_us");
    return g;
  }
  // Device time d (us) is at reset_ns + 1000 d / (1 + ppm 1e-6) (the module's sim_host_ns).
  [[nodiscard]] double true_ns(std::uint64_t k) const {
    const double d_ns = static_cast<double>(t0_us + static_cast<long>(k - k0) * period_us) * 1e3;
    return static_cast<double>(reset_ns) + d_ns / (1.0 + static_cast<double>(ppm) * 1e-6);
  }
  [[nodiscard]] std::uint64_t nearest_k(std::int64_t t_ns) const {
    const double d_us = static_cast<double>(t_ns - reset_ns) * (1.0 + static_cast<double>(ppm) * 1e-6) / 1e3;
    const double j = std::round((d_us - static_cast<double>(t0_us)) / static_cast<double>(period_us));
    return j < 0 ? k0 : k0 + static_cast<std::uint64_t>(j);
  }
};

// round(8192 sin(2 pi j / 50)): the module's table, computed independently.
long sine8192(std::uint64_t k) {
  return std::lround(8192.0 * std::sin(2.0 * std::numbers::pi * static_cast<double>(k % 50) / 50.0));
}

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

// ---- Data ready on INT1 ----

// Body x = chip z, y = chip x, z = chip y (a cyclic permutation: every axis moves).
constexpr std::array<double, 9> kCyclic{0, 0, 1, 1, 0, 0, 0, 1, 0};

TEST_F(SpiImuHil, DataReadyAt200HzIsScaledMappedAndStampedByTheEdges) {
  Icm42688Config c;
  c.gyro_fs_dps = 1000;  // the chip's codes double: the same physical pattern on another scale
  c.accel_fs_g = 8;
  c.R_i_s = kCyclic;
  auto imu = make_with_data_ready(c);
  ASSERT_EQ(imu->start(), IoStatus::ok) << imu->last_error();
  mark_started();  // the load figures from the configured rate on
  assert_not_ahead_ = false;
  const long edges0 = get_param("int1_edges");
  const auto s = run(*imu, 1000, 30000 * ms);  // 5 s at 200 Hz
  ASSERT_GE(s.size(), 1000U);
  const long chip_edges = get_param("int1_edges") - edges0;
  const ChipGrid grid = ChipGrid::read();
  ASSERT_EQ(grid.period_us, 5000);
  ASSERT_EQ(grid.ppm, 500);

  // The pattern in the chip's 2000 dps / 16 g codes: gyro (16, 0, sine), accel (0, 0, 2048).
  const double g_lsb = icm42688_gyro_rps_per_lsb(2000), a_lsb = icm42688_accel_mps2_per_lsb(16);
  std::size_t phase = 50;
  for (std::size_t j = 0; j < 50 && phase == 50; ++j) {
    bool on = true;
    for (std::size_t k = 0; k < 3; ++k) {
      on = on && std::lround(s[k].gyro_rps[0] / g_lsb) == sine8192(j + (s[k].seq - s[0].seq));
    }
    if (on) phase = j;
  }
  ASSERT_LT(phase, 50U) << "gyro (body x = chip z) of the first samples is not on the sine";
  const double period_ns = 5e6 / (1.0 + 500e-6);
  std::vector<double> err_us;
  std::size_t misplaced = 0, spacing_ok = 0, spacing_n = 0;
  double worst_step = 0.0;
  std::uint64_t k_first_own = 0;
  for (std::size_t j = 0; j < s.size(); ++j) {
    const ImuSample& x = s[j];
    // Scaled by the configured ranges and mapped: body (chip z, chip x, chip y).
    ASSERT_NEAR(x.gyro_rps[0], static_cast<double>(sine8192(phase + (x.seq - s[0].seq))) * g_lsb, 1e-9) << "sample " << j;
    ASSERT_NEAR(x.gyro_rps[1], 16 * g_lsb, 1e-12) << j;
    ASSERT_NEAR(x.gyro_rps[2], 0.0, 1e-12) << j;
    ASSERT_NEAR(x.accel_mps2[0], 2048 * a_lsb, 1e-9) << j;
    ASSERT_NEAR(x.accel_mps2[0], 9.80665, 1e-9) << j;
    ASSERT_NEAR(x.accel_mps2[1], 0.0, 1e-12) << j;
    ASSERT_NEAR(x.accel_mps2[2], 0.0, 1e-12) << j;
    ASSERT_NEAR(x.temperature_c, 25.0 + 10.0 / 2.07, 1e-4);
    // The chip sample whose true instant is nearest the stamp: the right one when the stamp is
    // within half a period of it (its sine value and its distance from the first agree).
    const std::uint64_t k = grid.nearest_k(x.t_ns);
    // The sample's own k: the one nearest the stamp with its sine phase (unique within 25 periods).
    std::uint64_t k_own = k;
    for (std::uint64_t d = 0; d <= 25; ++d) {
      if ((k + d) % 50 == (phase + (x.seq - s[0].seq)) % 50) { k_own = k + d; break; }
      if (k >= d && (k - d) % 50 == (phase + (x.seq - s[0].seq)) % 50) { k_own = k - d; break; }
    }
    const double err_ns = static_cast<double>(x.t_ns) - grid.true_ns(k_own);
    // Placed: the stamp within half a period of its own sample's true instant, and the chip's
    // count since the first sample equal to the seq step.
    if (j == 0) k_first_own = k_own;
    misplaced += std::abs(err_ns) < period_ns / 2 && k_own - k_first_own == x.seq - s[0].seq ? 0 : 1;
    if (j % 200 == 0) {
      std::printf("  sample %zu seq %llu: t_ns - its true instant %+.1f us\n", j, static_cast<unsigned long long>(x.seq),
                  err_ns / 1e3);
    }
    if (j == 0) continue;
    ASSERT_GT(x.seq, s[j - 1].seq);
    ASSERT_GT(x.t_ns, s[j - 1].t_ns);
    if (x.t_ns > s[0].t_ns + 1500 * ms) {  // after the clock model's warm-up (3 windows)
      err_us.push_back(err_ns / 1e3);
      const double step = static_cast<double>(x.t_ns - s[j - 1].t_ns) / static_cast<double>(x.seq - s[j - 1].seq);
      ++spacing_n;
      spacing_ok += std::abs(step - period_ns) < 20e3 ? 1 : 0;
      worst_step = std::max(worst_step, std::abs(step - period_ns));
    }
  }
  expect_loss_accounted(*imu);
  const auto st = imu->detailed_stats();
  EXPECT_GT(st.edges, 0U) << "no data-ready edge consumed";
  EXPECT_GT(chip_edges, 0);
  EXPECT_EQ(st.rest.result, RestCheckResult::passed);
  ASSERT_FALSE(err_us.empty());
  std::sort(err_us.begin(), err_us.end());
  const double med = err_us[err_us.size() / 2], lo = err_us.front(), hi = err_us.back();
  const bool check_time = kept_up(st);
  if (check_time) {
    EXPECT_EQ(gaps(s), 0U) << "samples lost although every edge came on time";
    EXPECT_EQ(st.hal.dropped, 0U);
    EXPECT_EQ(st.hal.rejected, 0U);
    EXPECT_EQ(misplaced, 0U) << "stamps more than half a period from their sample's true instant";
    EXPECT_LE(max_ahead_ns_, 1 * ms) << "a stamp in the future of its read";
    ASSERT_TRUE(st.drift_valid);
    EXPECT_NEAR(st.drift_ppm, -500.0, 100.0);
    ASSERT_GT(spacing_n, 500U);
    EXPECT_GE(static_cast<double>(spacing_ok), 0.95 * static_cast<double>(spacing_n));
    // The stamps are the edges' (gpiolib-cdev's hard handler, run inside the chip's timer)
    // through the clock model: within the least timer latency of the true instants.
    EXPECT_GT(lo, -300.0);
    EXPECT_LT(hi, 1000.0);
    EXPECT_LT(std::abs(med), 300.0);
  }
  report_load("data ready 200 Hz", st);
  std::printf("%zu samples, seq %llu..%llu; %zu/%zu steps within 20 us of the chip's %.3f us (worst %.1f us); "
              "t_ns - true instant after 1.5 s: min %+.1f median %+.1f max %+.1f us; %zu stamps nearer another sample; "
              "drift %.1f ppm (chip: -500); edges: chip %ld, consumed %llu; clock observations %llu, empty reads %llu, "
              "dropped %llu, rejected %llu, rest |a| %.4f |w| %.4f; newest stamp vs read return %+.3f ms\n",
              s.size(), static_cast<unsigned long long>(s.front().seq), static_cast<unsigned long long>(s.back().seq),
              spacing_ok, spacing_n, period_ns / 1e3, worst_step / 1e3, lo, med, hi, misplaced, st.drift_ppm, chip_edges,
              static_cast<unsigned long long>(st.edges), static_cast<unsigned long long>(st.clock_observations),
              static_cast<unsigned long long>(st.empty_reads), static_cast<unsigned long long>(st.hal.dropped),
              static_cast<unsigned long long>(st.hal.rejected), st.rest.accel_norm_mps2, st.rest.gyro_norm_rps,
              static_cast<double>(max_ahead_ns_) / 1e6);
}

TEST_F(SpiImuHil, DataReadyOverflowIsCountedAndStreamingRecovers) {
  auto imu = make_with_data_ready();
  ASSERT_EQ(imu->start(), IoStatus::ok) << imu->last_error();
  const auto before = run(*imu, 300, 10000 * ms);
  ASSERT_FALSE(before.empty());
  const long lost0 = get_param("samples_lost");
  // The reader stalls 1.5 s: 300 samples, the FIFO holds 128 and the kernel 16 edges.
  vio::rt::sleep_for_ns(1500 * ms);
  std::array<ImuSample, 256> out{};
  std::size_t n = 0;
  const std::uint64_t overflows0 = imu->detailed_stats().fifo_overflows;
  ASSERT_EQ(imu->read(out, n, 0), IoStatus::ok);
  const long lost = get_param("samples_lost") - lost0;
  EXPECT_EQ(n, ir::kFifoPackets);
  EXPECT_EQ(out[0].seq, before.back().seq + 1);
  EXPECT_EQ(imu->detailed_stats().fifo_overflows, overflows0 + 1);
  for (std::size_t k = 0; k < n; ++k) delivered_.push_back(out[k]);
  const auto after = run(*imu, 400, 10000 * ms);
  ASSERT_GE(after.size(), 400U);
  const std::uint64_t gap = after.front().seq - out[n - 1].seq - 1;
  EXPECT_GE(static_cast<long>(gap), lost);
  EXPECT_LE(static_cast<long>(gap), lost + 3);
  EXPECT_GT(gap, 150U);
  EXPECT_GT(after.front().t_ns, out[n - 1].t_ns);
  EXPECT_NEAR(static_cast<double>(after.front().t_ns - out[n - 1].t_ns), static_cast<double>(gap + 1) * 5e6, 3e6);
  expect_loss_accounted(*imu);
  // After the flush the edges pair with packets again: the last 200 stamps follow the chip's grid.
  const ChipGrid grid = ChipGrid::read();
  std::vector<double> err_us;
  for (std::size_t k = after.size() - 200; k < after.size(); ++k) {
    err_us.push_back((static_cast<double>(after[k].t_ns) - grid.true_ns(grid.nearest_k(after[k].t_ns))) / 1e3);
  }
  std::sort(err_us.begin(), err_us.end());
  const auto st = imu->detailed_stats();
  const double mean_ns = static_cast<double>(after.back().t_ns - after[200].t_ns) /
                         static_cast<double>(after.back().seq - after[200].seq);
  EXPECT_NEAR(mean_ns, 5e6, 0.1e6);
  std::printf("data ready, stall 1.5 s: kept %zu, chip lost %ld, seq gap %llu; dropped %llu = all gaps; then %zu samples "
              "(%llu gaps), mean %.1f us per seq step over the last 200, their t_ns - true instant min %+.1f median %+.1f "
              "max %+.1f us; edges consumed %llu\n",
              n, lost, static_cast<unsigned long long>(gap), static_cast<unsigned long long>(st.hal.dropped), after.size(),
              static_cast<unsigned long long>(gaps(after)), mean_ns / 1e3, err_us.front(), err_us[err_us.size() / 2],
              err_us.back(), static_cast<unsigned long long>(st.edges));
}

TEST_F(SpiImuHil, Int1FollowsIntSource0AndIntConfig) {
  // Poll mode: the driver's table enables no INT1 source, so the line stays quiet.
  auto imu = make();
  ASSERT_EQ(imu->start(), IoStatus::ok) << imu->last_error();
  GpiodEdgesConfig g = int1_line();
  g.edges = GpioEdgeKind::rising;
  GpiodEdges line(g);
  auto count_edges = [&](std::int64_t for_ns) {
    std::size_t n = 0;
    vio::hal::GpioEdge e;
    const std::int64_t end = vio::rt::monotonic_now_ns() + for_ns;
    while (vio::rt::monotonic_now_ns() < end) {
      if (line.wait(e, end - vio::rt::monotonic_now_ns()) == IoStatus::ok) ++n;
    }
    return n;
  };
  const long edges0 = get_param("int1_edges");
  ASSERT_GE(run(*imu, 40, 10000 * ms).size(), 40U);
  EXPECT_EQ(count_edges(0), 0U);
  EXPECT_EQ(get_param("int1_edges"), edges0);
  // Through a second handle: the registers as another driver would set them (bank 0).
  SpidevConfig sc;
  sc.path = node_;
  SpidevDevice raw(sc);
  auto write = [&](std::uint8_t reg, std::uint8_t v) {
    std::array<std::uint8_t, 2> tx{reg, v}, rx{};
    ASSERT_EQ(raw.transfer(tx, rx), IoStatus::ok);
  };
  auto read = [&](std::uint8_t reg) {
    std::array<std::uint8_t, 2> tx{static_cast<std::uint8_t>(reg | ir::kReadFlag), 0}, rx{};
    EXPECT_EQ(raw.transfer(tx, rx), IoStatus::ok);
    return rx[1];
  };
  // Latched, push-pull, active high, data ready on INT1: one edge, held until INT_STATUS is read.
  write(ir::INT_CONFIG, ir::INT_CONFIG_INT1_LATCHED | ir::INT_CONFIG_INT1_PUSH_PULL | ir::INT_CONFIG_INT1_ACTIVE_HIGH);
  write(ir::INT_SOURCE0, ir::INT_SOURCE0_UI_DRDY_INT1_EN);
  const std::size_t latched1 = count_edges(100 * ms);
  const std::uint8_t status = read(ir::INT_STATUS);
  const std::size_t latched2 = count_edges(100 * ms);
  EXPECT_EQ(latched1, 1U);
  EXPECT_NE(status & ir::INT_STATUS_DATA_RDY, 0);
  EXPECT_EQ(latched2, 1U);
  // Pulsed: an edge per sample (20 in 100 ms; fewer when the guest's interrupt thread runs late
  // and merges them).
  write(ir::INT_CONFIG, ir::INT_CONFIG_INT1_PUSH_PULL | ir::INT_CONFIG_INT1_ACTIVE_HIGH);
  (void)read(ir::INT_STATUS);
  const std::size_t pulsed = count_edges(200 * ms);
  EXPECT_GE(pulsed, 10U);
  EXPECT_LE(pulsed, 42U);
  // INT_ASYNC_RESET back at its reset value: the pin does not work (14.43).
  write(ir::INT_CONFIG1, ir::INT_CONFIG1_ASYNC_RESET);
  (void)count_edges(20 * ms);  // an edge already queued
  const std::size_t async = count_edges(100 * ms);
  EXPECT_EQ(async, 0U);
  std::printf("INT1: poll mode 0 edges; latched 1 edge per 100 ms until INT_STATUS (0x%02X) read, then 1 more; pulsed "
              "%zu edges in 200 ms (200 Hz); INT_ASYNC_RESET 1: %zu\n",
              status, pulsed, async);
}

TEST_F(SpiImuHil, DataReadyReadAllocatesNothing) {
  auto imu = make_with_data_ready();
  ASSERT_EQ(imu->start(), IoStatus::ok) << imu->last_error();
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
  EXPECT_GT(imu->detailed_stats().edges, 50U);
}

}  // namespace
