// Icm42688 against a scripted chip (spi_imu_fake_chip.hpp) on manual time: start-up (reset,
// WHO_AM_I, table written and read back), FIFO streaming with time stamps in poll and data-ready
// modes, drift, overflow, configuration drift, read errors and recovery, allocation.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <numbers>
#include <vector>

#include "spi_imu_fake_chip.hpp"
#include "vio/drivers/spi_imu/icm42688.hpp"
#include "vio/rt/alloc_guard.hpp"

namespace {

using namespace vio::drivers;
using vio::hal::ImuSample;
using vio::hal::IoStatus;
using test::FakeIcm42688Chip;
using test::FakeSpiLink;
namespace ir = vio::drivers::icm42688;

constexpr std::int64_t ms = 1'000'000;
constexpr std::int64_t us = 1'000;

// Encodes the sample index in accel x so tests know each sample's true instant.
Icm42688RawPacket indexed(std::uint64_t k, std::uint8_t, std::uint8_t afs) {
  Icm42688RawPacket p;
  p.header = ir::FIFO_HEADER_ACCEL | ir::FIFO_HEADER_GYRO | ir::FIFO_HEADER_TMST_ODR;
  p.accel = {static_cast<std::int16_t>(k % 30000), 0, static_cast<std::int16_t>(2048 << afs)};
  p.gyro = {0, 0, 0};
  p.temperature = 10;
  return p;
}

struct Rig {
  explicit Rig(Icm42688Config c = {}, bool with_edges = false) : config(c) {
    if (with_edges) {
      auto e = std::make_unique<FakeGpioEdges>(clock, 1 << 15);
      edges = e.get();
      chip.edges = edges;
      imu = std::make_unique<Icm42688>(c, std::make_unique<FakeSpiLink>(chip), std::move(e), &clock);
    } else {
      imu = std::make_unique<Icm42688>(c, std::make_unique<FakeSpiLink>(chip), nullptr, &clock);
    }
  }
  // Reads for dt_ns of manual time, with a consumer that comes back after a varying pause
  // (0..2.9 ms), as a real thread would; returns the samples.
  std::vector<ImuSample> run(std::int64_t dt_ns, std::vector<IoStatus>* statuses = nullptr) {
    std::vector<ImuSample> all;
    std::array<ImuSample, 32> out{};
    const std::int64_t end = clock.now_ns() + dt_ns;
    chip.script_edges_until(end + 100 * ms);  // data-ready mode; after start (the ODR is set)
    while (clock.now_ns() < end) {
      std::size_t n = 0;
      const IoStatus st = imu->read(out, n, 20 * ms);
      if (statuses != nullptr) statuses->push_back(st);
      all.insert(all.end(), out.begin(), out.begin() + static_cast<std::ptrdiff_t>(n));
      clock.advance_ns((pause++ * 337 % 30) * 100 * us);
    }
    return all;
  }
  // The true instant of a sample from the index in its accel x (indexed pattern).
  [[nodiscard]] std::int64_t truth_ns(const ImuSample& s) const {
    const double k = std::round(s.accel_mps2[0] / icm42688_accel_mps2_per_lsb(config.accel_fs_g));
    const auto k_now = static_cast<double>(chip.next_k());
    const double k_full = k_now - std::fmod(k_now - k, 30000.0);  // undo the % 30000
    return chip.sample_t_ns(static_cast<std::uint64_t>(k_full));
  }

  Icm42688Config config;
  FakeClock clock{1'000'000'000};
  FakeIcm42688Chip chip{clock};
  FakeGpioEdges* edges = nullptr;
  std::unique_ptr<Icm42688> imu;
  std::int64_t pause = 0;
};

TEST(Icm42688, StartResetsChecksIdentityAndWritesTheTable) {
  Rig r;
  const std::uint64_t resets_before = r.chip.resets;
  ASSERT_EQ(r.imu->start(), IoStatus::ok) << r.imu->last_error();
  EXPECT_EQ(r.chip.resets, resets_before + 1);  // soft reset
  EXPECT_STREQ(r.imu->last_error(), "");
  for (const auto& reg : r.imu->register_table()) {
    EXPECT_TRUE(matches(reg, r.chip.reg(reg.bank, reg.reg))) << describe_mismatch(reg, r.chip.reg(reg.bank, reg.reg));
  }
  EXPECT_EQ(r.chip.reg(0, ir::GYRO_CONFIG0), 0x07);
  EXPECT_EQ(r.chip.reg(0, ir::PWR_MGMT0), 0x0F);
  EXPECT_EQ(r.chip.reg(0, ir::INT_SOURCE0), 0x00);  // no data-ready line: interrupt off
  EXPECT_EQ(r.imu->detailed_stats().resets, 1U);
  r.imu->stop();
  EXPECT_EQ(r.chip.reg(0, ir::PWR_MGMT0), 0x00);  // sensors off
}

TEST(Icm42688, WrongWhoAmINamesDeviceAndValue) {
  Rig r;
  r.chip.who_am_i = 0x68;  // an MPU-6000 on this chip select
  EXPECT_EQ(r.imu->start(), IoStatus::no_device);
  EXPECT_STREQ(r.imu->last_error(),
               "ICM-42688 on /dev/spidev-fake: WHO_AM_I (0x75) read 0x68, expected 0x47 (another chip on this chip select?)");
  r.chip.who_am_i = 0xFF;  // MISO floating high
  EXPECT_EQ(r.imu->start(), IoStatus::no_device);
  EXPECT_STREQ(r.imu->last_error(),
               "ICM-42688 on /dev/spidev-fake: WHO_AM_I (0x75) read 0xFF, expected 0x47 (nothing answers: check wiring, "
               "chip select and SPI mode)");
  std::array<ImuSample, 4> out{};
  std::size_t n = 7;
  EXPECT_EQ(r.imu->read(out, n, 0), IoStatus::not_started);
  EXPECT_EQ(n, 0U);
  r.chip.who_am_i = ir::kWhoAmIValue;
  EXPECT_EQ(r.imu->start(), IoStatus::ok);
}

TEST(Icm42688, RegisterThatDoesNotStickFailsStart) {
  Rig r;
  r.chip.stuck_reg = ir::PWR_MGMT0;
  EXPECT_EQ(r.imu->start(), IoStatus::io_error);
  EXPECT_STREQ(r.imu->last_error(),
               "ICM-42688 on /dev/spidev-fake: configuration did not stick: PWR_MGMT0 (bank 0, 0x4E) reads 0x00, "
               "expected bits 0x0F set and 0x30 clear");
}

TEST(Icm42688, TransferFailureAtStartIsNamed) {
  Rig r;
  r.chip.fail_transfers = 1;
  EXPECT_EQ(r.imu->start(), IoStatus::io_error);
  EXPECT_STREQ(r.imu->last_error(), "ICM-42688 on /dev/spidev-fake: soft reset (DEVICE_CONFIG write) failed: io_error");
  r.chip.fail_transfers = 1;
  r.chip.fail_status = IoStatus::no_device;
  EXPECT_EQ(r.imu->start(), IoStatus::no_device);
}

TEST(Icm42688, PollModeStreamsScaledContiguousSamples) {
  Rig r;  // default pattern: +1 g on z, gyro x 16 LSB, gyro z a 50-sample sine
  ASSERT_EQ(r.imu->start(), IoStatus::ok);
  std::array<ImuSample, 8> none{};
  std::size_t n = 0;
  EXPECT_EQ(r.imu->read(std::span<ImuSample>(none.data(), 0), n, 0), IoStatus::bad_data);
  const auto s = r.run(3000 * ms);
  ASSERT_GT(s.size(), 590U);
  const double g_lsb = icm42688_gyro_rps_per_lsb(2000);
  // The sine's phase from the first sample, then every sample must follow it: none lost or repeated.
  std::size_t phase = 50;
  for (std::size_t j = 0; j < 50; ++j) {
    if (std::lround(s[0].gyro_rps[2] / g_lsb) == std::lround(8192.0 * std::sin(2.0 * std::numbers::pi * static_cast<double>(j) / 50.0))) {
      phase = j;
      break;
    }
  }
  ASSERT_LT(phase, 50U);
  for (std::size_t k = 0; k < s.size(); ++k) {
    ASSERT_EQ(s[k].seq, k);
    EXPECT_NEAR(s[k].accel_mps2[2], 9.80665, 1e-9);
    EXPECT_DOUBLE_EQ(s[k].accel_mps2[0], 0.0);
    EXPECT_NEAR(s[k].gyro_rps[0], 16 * g_lsb, 1e-12);
    const double want = std::round(8192.0 * std::sin(2.0 * std::numbers::pi * static_cast<double>((phase + k) % 50) / 50.0)) * g_lsb;
    ASSERT_NEAR(s[k].gyro_rps[2], want, 1e-9) << "sample " << k;
    EXPECT_NEAR(s[k].temperature_c, 25.0 + 10.0 / 2.07, 1e-4);
    if (k > 0) {
      ASSERT_GT(s[k].t_ns, s[k - 1].t_ns);
      // Once the clock model has its slope (two 0.5 s windows), the spacing is the chip's own;
      // before, its offset is a running minimum that steps as less delayed reads come in.
      if (s[k].t_ns > s.front().t_ns + 1500 * ms) {
        EXPECT_NEAR(static_cast<double>(s[k].t_ns - s[k - 1].t_ns), 5.0 * ms, 5.0 * us);
      }
    }
  }
  const auto st = r.imu->detailed_stats();
  EXPECT_EQ(st.hal.samples, s.size());
  EXPECT_EQ(st.hal.dropped, 0U);
  EXPECT_EQ(st.hal.rejected, 0U);
  EXPECT_EQ(st.fifo_overflows, 0U);
  EXPECT_GT(st.config_checks, 10U);
  EXPECT_EQ(st.config_rewrites, 0U);
  EXPECT_EQ(st.rest.result, RestCheckResult::passed);
  EXPECT_NEAR(st.rest.accel_norm_mps2, 9.80665, 1e-6);
}

TEST(Icm42688, PollModeTimestampsTrackTheSampleInstants) {
  Icm42688Config c;
  Rig r(c);
  r.chip.pattern = indexed;
  r.chip.clock_ppm = 400.0;  // the chip's oscillator runs 400 ppm fast
  ASSERT_EQ(r.imu->start(), IoStatus::ok);
  const auto s = r.run(6000 * ms);
  ASSERT_GT(s.size(), 1100U);
  double worst = 0.0;
  for (std::size_t k = 0; k < s.size(); ++k) {
    if (s[k].t_ns < s.front().t_ns + 1500 * ms) continue;  // clock model warm-up (two windows)
    worst = std::max(worst, std::abs(static_cast<double>(s[k].t_ns - r.truth_ns(s[k]))));
  }
  // Polled: stamps can only be late by the least read latency the lower envelope found.
  EXPECT_LT(worst, 300.0 * us);
  const auto st = r.imu->detailed_stats();
  ASSERT_TRUE(st.drift_valid);
  EXPECT_NEAR(st.drift_ppm, -400.0, 40.0);  // host - device falls as the device runs fast
  std::printf("poll mode: worst |t - truth| %.1f us, drift %.1f ppm (true -400)\n", worst / 1e3, st.drift_ppm);
}

TEST(Icm42688, PreemptedCountReadsAreNotClockObservations) {
  Rig r;
  r.chip.pattern = indexed;
  ASSERT_EQ(r.imu->start(), IoStatus::ok);
  (void)r.run(600 * ms);
  // Early, while the clock model has one or two windows, for 1.2 s every FIFO_COUNT read
  // returns 30 ms late (a stalled thread or vCPU): those windows' minima would be 30 ms high and,
  // as the newest, on the lower envelope, bending the line.
  r.chip.count_read_delay_ns = 30 * ms;
  auto s = r.run(1200 * ms);
  r.chip.count_read_delay_ns = 0;
  const auto later = r.run(2000 * ms);
  s.insert(s.end(), later.begin(), later.end());
  double worst = 0.0;
  for (const auto& x : s) worst = std::max(worst, std::abs(static_cast<double>(x.t_ns - r.truth_ns(x))));
  EXPECT_LT(worst, 300.0 * us);
  const auto st = r.imu->detailed_stats();
  EXPECT_GT(st.slow_count_reads, 30U);
  EXPECT_EQ(st.clock_resets, 0U);
  std::printf("preempted reads: %llu skipped, worst |t - truth| %.1f us\n",
              static_cast<unsigned long long>(st.slow_count_reads), worst / 1e3);
}

TEST(Icm42688, DataReadyEdgesStampToTheMicrosecond) {
  Icm42688Config c;
  c.fixed_latency_ns = 20 * us;  // the edge's interrupt latency, known for this board
  Rig r(c, true);
  r.chip.pattern = indexed;
  r.chip.clock_ppm = -250.0;
  ASSERT_EQ(r.imu->start(), IoStatus::ok);
  EXPECT_EQ(r.chip.reg(0, ir::INT_SOURCE0), ir::INT_SOURCE0_UI_DRDY_INT1_EN);
  const auto s = r.run(4000 * ms);
  ASSERT_GT(s.size(), 790U);
  double worst = 0.0;
  for (std::size_t k = 1; k < s.size(); ++k) {
    ASSERT_EQ(s[k].seq, s[k - 1].seq + 1);
    if (s[k].t_ns < s.front().t_ns + 1500 * ms) continue;
    worst = std::max(worst, std::abs(static_cast<double>(s[k].t_ns - r.truth_ns(s[k]))));
  }
  EXPECT_LT(worst, 3.0 * us);
  const auto st = r.imu->detailed_stats();
  EXPECT_GT(st.edges, 700U);
  EXPECT_GT(st.clock_observations, 700U);
  EXPECT_NEAR(st.drift_ppm, 250.0, 5.0);
  std::printf("data-ready: worst |t - truth| %.2f us, drift %.2f ppm (true +250)\n", worst / 1e3, st.drift_ppm);
}

TEST(Icm42688, AxisMappingAndFullScale) {
  Icm42688Config c;
  c.accel_fs_g = 4;
  c.gyro_fs_dps = 250;
  c.R_i_s = {0, 1, 0, -1, 0, 0, 0, 0, 1};  // x_i = y_s, y_i = -x_s (board turned by -90 deg about z)
  Rig r(c);
  r.chip.pattern = [](std::uint64_t, std::uint8_t, std::uint8_t) {
    Icm42688RawPacket p;
    p.header = ir::FIFO_HEADER_ACCEL | ir::FIFO_HEADER_GYRO | ir::FIFO_HEADER_TMST_ODR;
    p.accel = {100, 200, 8192};  // 8192 LSB/g at 4 g
    p.gyro = {131, -262, 0};     // 131 LSB/dps at 250 dps: 1 and -2 dps
    return p;
  };
  ASSERT_EQ(r.imu->start(), IoStatus::ok);
  EXPECT_EQ(r.chip.reg(0, ir::ACCEL_CONFIG0), 0x47);
  const auto s = r.run(100 * ms);
  ASSERT_FALSE(s.empty());
  const double a = 4.0 / 32768.0 * 9.80665;
  EXPECT_NEAR(s[0].accel_mps2[0], 200 * a, 1e-12);
  EXPECT_NEAR(s[0].accel_mps2[1], -100 * a, 1e-12);
  EXPECT_NEAR(s[0].accel_mps2[2], 9.80665, 1e-12);
  const double dps = std::numbers::pi / 180.0;
  EXPECT_NEAR(s[0].gyro_rps[0], -262.0 * 250.0 / 32768.0 * dps, 1e-12);
  EXPECT_NEAR(s[0].gyro_rps[1], -131.0 * 250.0 / 32768.0 * dps, 1e-12);
}

TEST(Icm42688, FifoOverflowIsCountedAndTheGapShowsInSeq) {
  Rig r;
  r.chip.pattern = indexed;
  ASSERT_EQ(r.imu->start(), IoStatus::ok);
  auto before = r.run(500 * ms);
  ASSERT_FALSE(before.empty());
  r.clock.advance_ns(1000 * ms);  // the reader stalls for 1 s: 200 samples, the FIFO holds 128
  std::array<ImuSample, 256> out{};
  std::size_t n = 0;
  ASSERT_EQ(r.imu->read(out, n, 0), IoStatus::ok);
  EXPECT_EQ(n, ir::kFifoPackets);
  EXPECT_EQ(out[0].seq, before.back().seq + 1);  // the kept samples follow on
  EXPECT_EQ(out[n - 1].seq, out[0].seq + n - 1);
  EXPECT_EQ(r.imu->detailed_stats().fifo_overflows, 1U);
  const auto after = r.run(500 * ms);
  ASSERT_FALSE(after.empty());
  const std::uint64_t gap = after.front().seq - out[n - 1].seq - 1;
  const auto st = r.imu->detailed_stats();
  EXPECT_EQ(st.hal.dropped, gap);
  EXPECT_GE(gap, 70U);  // 200 + (up to 3) generated, 128 kept
  EXPECT_LE(gap, 76U);
  // The gap spans many 65.536 ms wraps, resolved from the host clock: the stamps stay right.
  // (and the full FIFO's stale newest packet was not taken as a clock observation: the stamps
  // after the stall are as good as before it).
  for (const auto& s : after) EXPECT_LT(std::abs(static_cast<double>(s.t_ns - r.truth_ns(s))), 0.5 * ms);
  EXPECT_NEAR(static_cast<double>(after.front().t_ns - out[n - 1].t_ns), static_cast<double>(gap + 1) * 5.0 * ms, 0.5 * ms);
  std::printf("overflow: kept %zu, dropped %llu\n", n, static_cast<unsigned long long>(gap));
}

TEST(Icm42688, ChangedConfigurationIsRewritten) {
  Rig r;
  ASSERT_EQ(r.imu->start(), IoStatus::ok);
  (void)r.run(200 * ms);
  r.chip.set_reg(0, ir::GYRO_CONFIG0, 0x06);  // ODR back to 1 kHz behind our back
  (void)r.run(1000 * ms);
  auto st = r.imu->detailed_stats();
  EXPECT_EQ(st.config_rewrites, 1U);
  EXPECT_EQ(r.chip.reg(0, ir::GYRO_CONFIG0), 0x07);

  r.chip.self_reset();  // a brown-out: every register back to its reset value, sensors off
  const auto s = r.run(2000 * ms);
  st = r.imu->detailed_stats();
  EXPECT_GE(st.config_rewrites, 5U);
  EXPECT_EQ(st.reinits, 2U);
  EXPECT_EQ(r.chip.reg(0, ir::PWR_MGMT0), 0x0F);
  // Streaming resumed: the last second is complete (about 200 samples at 5 ms).
  std::size_t last_second = 0;
  for (const auto& x : s) last_second += x.t_ns > s.back().t_ns - 1000 * ms ? 1 : 0;
  EXPECT_GE(last_second, 195U);
  for (std::size_t k = 1; k < s.size(); ++k) ASSERT_GT(s[k].t_ns, s[k - 1].t_ns);
}

TEST(Icm42688, ReadErrorsAreCountedThenTheChipIsReinitialised) {
  Icm42688Config c;
  c.max_consecutive_errors = 3;
  Rig r(c);
  ASSERT_EQ(r.imu->start(), IoStatus::ok);
  const auto s1 = r.run(300 * ms);
  r.chip.fail_transfers = 3;
  std::vector<IoStatus> statuses;
  const auto s2 = r.run(500 * ms, &statuses);
  ASSERT_GE(statuses.size(), 3U);
  EXPECT_EQ(statuses[0], IoStatus::io_error);
  EXPECT_EQ(statuses[1], IoStatus::io_error);
  EXPECT_EQ(statuses[2], IoStatus::io_error);
  ASSERT_GT(s2.size(), 80U);
  EXPECT_GT(s2.front().seq, s1.back().seq);
  EXPECT_GT(s2.front().t_ns, s1.back().t_ns);
  const auto st = r.imu->detailed_stats();
  EXPECT_EQ(st.hal.read_errors, 3U);
  EXPECT_EQ(st.reinits, 1U);
  EXPECT_EQ(st.resets, 2U);
}

TEST(Icm42688, PersistentFailureRetriesWithBackOff) {
  Icm42688Config c;
  c.reinit_backoff_ns = 50 * ms;
  Rig r(c);
  ASSERT_EQ(r.imu->start(), IoStatus::ok);
  r.chip.fail_transfers = 1'000'000;
  std::array<ImuSample, 8> out{};
  std::size_t n = 0;
  const std::int64_t end = r.clock.now_ns() + 1000 * ms;
  int calls = 0;
  while (r.clock.now_ns() < end) {
    const IoStatus st = r.imu->read(out, n, 5 * ms);
    EXPECT_NE(st, IoStatus::ok);
    r.clock.advance_ns(1 * ms);
    ++calls;
  }
  const auto st = r.imu->detailed_stats();
  EXPECT_GE(st.reinits, 15U);
  EXPECT_LE(st.reinits, 22U);  // 1 s / 50 ms, not one per call
  EXPECT_GT(calls, 100);
  r.chip.fail_transfers = 0;
  const auto s = r.run(300 * ms);
  EXPECT_GT(s.size(), 40U);
}

TEST(Icm42688, MisalignedPacketFlushesAndResynchronises) {
  Rig r;
  r.chip.pattern = indexed;
  ASSERT_EQ(r.imu->start(), IoStatus::ok);
  (void)r.run(200 * ms);
  const std::array<std::uint8_t, 16> junk{0x12, 0x34};
  r.chip.inject_fifo_bytes(junk);
  const auto s = r.run(500 * ms);
  const auto st = r.imu->detailed_stats();
  EXPECT_EQ(st.bad_headers, 1U);
  EXPECT_GE(st.fifo_flushes, 2U);  // start + this one
  ASSERT_GT(s.size(), 90U);
  for (const auto& x : s) {
    EXPECT_LT(std::abs(static_cast<double>(x.t_ns - r.truth_ns(x))), 3.0 * ms);
  }
}

TEST(Icm42688, InvalidMarkersAreRejectedNotCountedAsLost) {
  Rig r;
  std::uint64_t bad_from = 0;
  r.chip.pattern = [&](std::uint64_t k, std::uint8_t g, std::uint8_t a) {
    Icm42688RawPacket p = indexed(k, g, a);
    if (bad_from == 0) bad_from = k;
    if (k < bad_from + 3) p.gyro[1] = ir::kInvalidSample;  // the gyro starting up
    return p;
  };
  ASSERT_EQ(r.imu->start(), IoStatus::ok);
  const auto s = r.run(200 * ms);
  ASSERT_FALSE(s.empty());
  const auto st = r.imu->detailed_stats();
  EXPECT_EQ(st.invalid_samples, 3U);
  EXPECT_EQ(st.hal.rejected, 3U);
  EXPECT_EQ(st.hal.dropped, 0U);
  EXPECT_EQ(s.front().seq, 3U);  // seq still counts them
}

TEST(Icm42688, DeadAccelerometerFailsTheRestCheckButStreams) {
  Rig r;
  r.chip.pattern = [](std::uint64_t, std::uint8_t, std::uint8_t) {
    Icm42688RawPacket p;
    p.header = ir::FIFO_HEADER_ACCEL | ir::FIFO_HEADER_GYRO | ir::FIFO_HEADER_TMST_ODR;
    return p;  // all zero
  };
  ASSERT_EQ(r.imu->start(), IoStatus::ok);
  const auto s = r.run(1500 * ms);
  EXPECT_GT(s.size(), 250U);
  const auto st = r.imu->detailed_stats();
  EXPECT_EQ(st.rest.result, RestCheckResult::failed);
  EXPECT_EQ(st.rest.samples, 200U);
  EXPECT_NEAR(st.rest.accel_norm_mps2, 0.0, 1e-12);
}

TEST(Icm42688, ReadAllocatesNothing) {
  for (const bool edges : {false, true}) {
    Rig r({}, edges);
    ASSERT_EQ(r.imu->start(), IoStatus::ok);
    (void)r.run(300 * ms);
    r.chip.script_edges_until(r.clock.now_ns() + 3000 * ms);
    std::array<ImuSample, 32> out{};
    std::size_t allocations = 0, got = 0;
    for (int k = 0; k < 300; ++k) {
      std::size_t n = 0;
      vio::rt::AllocGuard guard;
      const IoStatus st = r.imu->read(out, n, 20 * ms);
      allocations += guard.allocations();
      got += st == IoStatus::ok ? n : 0;
      r.clock.advance_ns((k % 7) * ms);
    }
    EXPECT_EQ(allocations, 0U) << (edges ? "data-ready" : "poll");
    EXPECT_GT(got, 250U);
  }
}

}  // namespace
