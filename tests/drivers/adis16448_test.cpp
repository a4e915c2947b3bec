// Adis16448 against a scripted chip (adis16448_fake_chip.hpp) on manual time: start-up (reset,
// PROD_ID, self-test, table written and read back), data-ready streaming against the true sample
// instants with drift, scale and axis mapping, missed edges and overruns, the periodic re-check
// after a brown-out, bad frames, read errors and recovery, polling, allocation.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "adis16448_fake_chip.hpp"
#include "vio/drivers/spi_imu/adis16448.hpp"
#include "vio/rt/alloc_guard.hpp"

namespace {

using namespace vio::drivers;
using test::FakeAdis16448Chip;
using test::FakeAdis16448Link;
using vio::hal::ImuSample;
using vio::hal::IoStatus;
namespace ar = vio::drivers::adis16448;

constexpr std::int64_t ms = 1'000'000;
constexpr std::int64_t us = 1'000;

// Sample index k in accel x (mod 30000) so tests know each sample's true instant.
Adis16448RawFrame indexed(std::uint64_t k) {
  Adis16448RawFrame f;
  f.accel = {static_cast<std::int16_t>(k % 30000), 0, 1200};
  f.gyro = {static_cast<std::int16_t>(k % 7), 0, 0};  // consecutive frames always differ
  f.baro = 50650;
  return f;
}

struct Rig {
  explicit Rig(Adis16448Config c = {}, bool with_edges = true) : config(c) {
    auto owned = std::make_unique<FakeAdis16448Link>(chip);
    link = owned.get();
    if (with_edges) {
      auto e = std::make_unique<FakeGpioEdges>(clock, 1 << 16);
      edges = e.get();
      chip.edges = edges;
      imu = std::make_unique<Adis16448>(c, std::move(owned), std::move(e), &clock);
    } else {
      imu = std::make_unique<Adis16448>(c, std::move(owned), nullptr, &clock);
    }
  }
  // Reads for dt_ns of manual time; the consumer comes back after a pause of pause_ns each time.
  // Data-ready edges are scripted 30 ms ahead of the clock.
  // pause_ns < 0: a varying pause of 0..-pause_ns (a real thread's wake-up jitter).
  std::vector<ImuSample> run(std::int64_t dt_ns, std::int64_t pause_ns = 300 * us) {
    std::vector<ImuSample> all;
    std::array<ImuSample, 4> out{};
    const std::int64_t end = clock.now_ns() + dt_ns;
    while (clock.now_ns() < end) {
      // Edges a little ahead only: the chip's own pulses, at whatever rate it runs now.
      chip.script_edges_until(clock.now_ns() + 30 * ms);
      std::size_t n = 0;
      const IoStatus st = imu->read(out, n, 20 * ms);
      if (st == IoStatus::ok) all.insert(all.end(), out.begin(), out.begin() + static_cast<std::ptrdiff_t>(n));
      clock.advance_ns(pause_ns >= 0 ? pause_ns : (pauses++ * 337 % 100) * (-pause_ns / 100));
    }
    return all;
  }
  [[nodiscard]] std::int64_t truth_ns(const ImuSample& s) const {
    const double k = std::round(s.accel_mps2[0] / adis16448_accel_mps2_per_lsb());
    const auto k_now = static_cast<double>(chip.current_k());
    const double k_full = k_now - std::fmod(k_now - k, 30000.0);
    return chip.sample_t_ns(static_cast<std::uint64_t>(k_full));
  }

  Adis16448Config config;
  FakeClock clock{1'000'000'000};
  FakeAdis16448Chip chip{clock};
  FakeAdis16448Link* link = nullptr;
  FakeGpioEdges* edges = nullptr;
  std::unique_ptr<Adis16448> imu;
  std::int64_t pauses = 0;
};

TEST(Adis16448, StartResetsChecksIdentitySelfTestsAndWritesTheTable) {
  Rig r;
  const std::uint64_t resets_before = r.chip.resets;
  ASSERT_EQ(r.imu->start(), IoStatus::ok) << r.imu->last_error();
  EXPECT_STREQ(r.imu->last_error(), "");
  EXPECT_EQ(r.chip.resets, resets_before + 1);  // one software reset
  EXPECT_EQ(r.chip.self_tests, 1U);
  EXPECT_EQ(r.chip.reg(ar::SENS_AVG), 0x0400);   // +-1000 deg/s, no filter
  EXPECT_EQ(r.chip.reg(ar::SMPL_PRD), 0x0201);   // D = 2: 204.8 Hz
  EXPECT_EQ(r.chip.reg(ar::MSC_CTRL), 0x0016);   // data ready on DIO1 active high, burst CRC
  EXPECT_GE(r.link->min_stall_us, ar::kStallUs);  // tSTALL between 16-bit frames
  EXPECT_FALSE(r.link->odd_frames);
  const auto st = r.imu->detailed_stats();
  EXPECT_EQ(st.self_test, Adis16448SelfTest::passed);
  EXPECT_EQ(st.resets, 1U);
  EXPECT_EQ(r.imu->period_ns(), 4'882'812);
}

TEST(Adis16448, WrongProdIdIsNoDeviceNamingWhatWasRead) {
  {
    Rig r;
    r.chip.prod_id = 0x4068;
    EXPECT_EQ(r.imu->start(), IoStatus::no_device);
    EXPECT_STREQ(r.imu->last_error(),
                 "ADIS16448 on /dev/spidev-fake: PROD_ID (0x56) read 0x4068, expected 0x4040 (16448) "
                 "(another chip on this chip select?)");
    std::size_t n = 9;
    std::array<ImuSample, 1> out{};
    EXPECT_EQ(r.imu->read(out, n, 0), IoStatus::not_started);
    EXPECT_EQ(n, 0U);
  }
  {
    Rig r;
    r.chip.prod_id = 0x0000;
    EXPECT_EQ(r.imu->start(), IoStatus::no_device);
    EXPECT_NE(std::string(r.imu->last_error()).find("read 0x0000, expected 0x4040 (16448) (nothing answers"),
              std::string::npos)
        << r.imu->last_error();
  }
}

TEST(Adis16448, RegisterThatDoesNotStickIsNamed) {
  Rig r;
  r.chip.stuck_reg = ar::SMPL_PRD;
  EXPECT_EQ(r.imu->start(), IoStatus::io_error);
  EXPECT_STREQ(r.imu->last_error(),
               "ADIS16448 on /dev/spidev-fake: configuration did not stick: SMPL_PRD (0x36) reads 0x0001, "
               "expected bits 0x0201 set and 0x1D00 clear");
}

TEST(Adis16448, ChipWithoutBurstCrcIsNamedAndRunsWithCrcOff) {
  {
    Rig r;
    r.chip.has_crc = false;
    EXPECT_EQ(r.imu->start(), IoStatus::io_error);
    EXPECT_NE(std::string(r.imu->last_error()).find("MSC_CTRL (0x34) reads 0x0006"), std::string::npos);
    EXPECT_NE(std::string(r.imu->last_error()).find("set burst_crc false"), std::string::npos) << r.imu->last_error();
  }
  Adis16448Config c;
  c.burst_crc = false;
  Rig r(c);
  r.chip.has_crc = false;
  r.chip.pattern = indexed;
  ASSERT_EQ(r.imu->start(), IoStatus::ok) << r.imu->last_error();
  const auto s = r.run(1000 * ms);
  EXPECT_GT(s.size(), 195U);
  EXPECT_EQ(r.imu->stats().rejected, 0U);
}

TEST(Adis16448, SelfTestFailureOfAnInertialAxisIsFatalMagnetometerIsNot) {
  {
    Rig r;
    r.chip.self_test_diag = 1U << 11;  // gyro Y
    EXPECT_EQ(r.imu->start(), IoStatus::io_error);
    EXPECT_STREQ(r.imu->last_error(),
                 "ADIS16448 on /dev/spidev-fake: self-test failed: DIAG_STAT (0x3C) 0x0820, failing: gyro Y");
    EXPECT_EQ(r.imu->detailed_stats().self_test, Adis16448SelfTest::failed);
  }
  Rig r;
  r.chip.self_test_diag = ar::DIAG_MAG_TEST_FAIL;
  ASSERT_EQ(r.imu->start(), IoStatus::ok) << r.imu->last_error();
  const auto st = r.imu->detailed_stats();
  EXPECT_EQ(st.self_test, Adis16448SelfTest::passed);
  EXPECT_EQ(st.self_test_diag, ar::DIAG_SELF_TEST_FAIL | ar::DIAG_MAG_TEST_FAIL);
}

void expect_stream_matches_truth(double ppm) {
  Adis16448Config c;
  c.fixed_latency_ns = 5 * us;  // the board's known edge latency
  Rig r(c);
  r.chip.pattern = indexed;
  r.chip.clock_ppm = ppm;
  r.chip.edge_jitter_ns = 60 * us;  // interrupt latency jitter on top
  ASSERT_EQ(r.imu->start(), IoStatus::ok) << r.imu->last_error();
  const auto s = r.run(20'000 * ms);
  ASSERT_GT(s.size(), 4000U);
  double worst = 0.0;
  for (std::size_t k = 1; k < s.size(); ++k) {
    ASSERT_EQ(s[k].seq, s[k - 1].seq + 1) << k;
    ASSERT_GT(s[k].t_ns, s[k - 1].t_ns);
    if (s[k].t_ns < s.front().t_ns + 5000 * ms) continue;
    const double e = std::abs(static_cast<double>(s[k].t_ns - r.truth_ns(s[k])));
    worst = std::max(worst, e);
  }
  const auto st = r.imu->detailed_stats();
  EXPECT_LT(worst, 10.0 * us);  // the edges alone are off by 0..60 us
  EXPECT_EQ(st.hal.dropped, 0U);
  EXPECT_EQ(st.overruns, 0U);
  EXPECT_TRUE(st.drift_valid);
  EXPECT_NEAR(st.drift_ppm, -ppm, 5.0);
  std::printf("data-ready, chip %+.0f ppm: worst |t - truth| %.2f us after 5 s, drift %.2f ppm, %zu samples\n", ppm,
              worst / 1e3, st.drift_ppm, s.size());
}

TEST(Adis16448, DataReadyStampsFollowTheChipClockSlow) { expect_stream_matches_truth(-300.0); }
TEST(Adis16448, DataReadyStampsFollowTheChipClockFast) { expect_stream_matches_truth(+200.0); }

TEST(Adis16448, ScaleAndAxisMappingIntoTheBodyFrame) {
  Adis16448Config c;
  // Body x = chip y, body y = -chip x, body z = chip z (a 90 deg yaw mount).
  c.R_i_s = {0, 1, 0, -1, 0, 0, 0, 0, 1};
  c.gyro_range_dps = 500;
  Rig r(c);
  r.chip.pattern = [](std::uint64_t k) {
    Adis16448RawFrame f;
    f.gyro = {100, -50, static_cast<std::int16_t>(7 + 8 * (k % 2))};  // 0.02 deg/s per LSB at +-500
    f.accel = {1200, 0, -600};
    f.temp = 0x0FFF;
    return f;
  };
  ASSERT_EQ(r.imu->start(), IoStatus::ok) << r.imu->last_error();
  const auto s = r.run(200 * ms);
  ASSERT_FALSE(s.empty());
  const double d2r = std::numbers::pi / 180.0;
  const double a = 0.833e-3 * 9.80665;
  const ImuSample& x = s.back();
  EXPECT_NEAR(x.gyro_rps[0], -50 * 0.02 * d2r, 1e-12);    // body x = chip y
  EXPECT_NEAR(x.gyro_rps[1], -100 * 0.02 * d2r, 1e-12);   // body y = -chip x
  EXPECT_TRUE(std::abs(x.gyro_rps[2] - 7 * 0.02 * d2r) < 1e-12 || std::abs(x.gyro_rps[2] - 15 * 0.02 * d2r) < 1e-12);
  EXPECT_NEAR(x.accel_mps2[0], 0.0, 1e-12);
  EXPECT_NEAR(x.accel_mps2[1], -1200 * a, 1e-12);
  EXPECT_NEAR(x.accel_mps2[2], -600 * a, 1e-12);
  EXPECT_NEAR(x.temperature_c, 31.0 - 0.07386, 1e-5);
}

TEST(Adis16448, OverrunAndLostEdgesShowAsSeqGaps) {
  Rig r;
  r.chip.pattern = indexed;
  ASSERT_EQ(r.imu->start(), IoStatus::ok) << r.imu->last_error();
  auto s = r.run(2000 * ms);
  ASSERT_GT(s.size(), 350U);
  std::array<ImuSample, 1> out{};
  std::size_t n = 0;
  // The reader stalls for 3.5 periods: three edges queued, the registers hold the newest sample.
  r.clock.advance_ns(r.imu->period_ns() * 7 / 2);
  ASSERT_EQ(r.imu->read(out, n, 20 * ms), IoStatus::ok);
  EXPECT_GE(out[0].seq, s.back().seq + 3);
  auto st = r.imu->detailed_stats();
  EXPECT_EQ(st.overruns, 1U);
  const std::uint64_t gap = out[0].seq - s.back().seq - 1;
  EXPECT_EQ(st.hal.dropped, gap);
  // The sample read is the newest one: its stamp is its true instant.
  EXPECT_LT(std::abs(static_cast<double>(out[0].t_ns - r.truth_ns(out[0]))), 30.0 * us);
  // An edge lost in the kernel queue: that sample is skipped, no overrun.
  const std::uint64_t seq_before = out[0].seq;
  r.edges->drop_next(1);
  ASSERT_EQ(r.imu->read(out, n, 20 * ms), IoStatus::ok);
  EXPECT_EQ(out[0].seq, seq_before + 2);
  st = r.imu->detailed_stats();
  EXPECT_EQ(st.overruns, 1U);
  EXPECT_EQ(st.hal.dropped, gap + 1);
  EXPECT_LT(std::abs(static_cast<double>(out[0].t_ns - r.truth_ns(out[0]))), 30.0 * us);
}

TEST(Adis16448, RecheckFindsABrownOutAndRestoresTheConfiguration) {
  Adis16448Config c;
  c.recheck_every_reads = 5;
  Rig r(c);
  r.chip.pattern = indexed;
  ASSERT_EQ(r.imu->start(), IoStatus::ok) << r.imu->last_error();
  auto before = r.run(1000 * ms);
  ASSERT_GT(before.size(), 190U);
  r.chip.self_reset();
  EXPECT_EQ(r.chip.reg(ar::SMPL_PRD), ar::SMPL_PRD_RESET);
  // Data ready continues (scripted edges), the CRC is gone: bad frames, then the re-check.
  auto after = r.run(1000 * ms);
  const auto st = r.imu->detailed_stats();
  EXPECT_GE(st.reinits, 1U);
  EXPECT_EQ(st.config_rewrites, 3U);  // all three table registers were back at their defaults
  EXPECT_EQ(r.chip.reg(ar::SMPL_PRD), 0x0201);
  EXPECT_EQ(r.chip.reg(ar::SENS_AVG), 0x0400);
  EXPECT_EQ(r.chip.reg(ar::MSC_CTRL), 0x0016);
  // The first bad frame (no CRC word any more) triggers the check at once; the frames read in
  // between are those of the chip's 819.2 Hz reset rate until the rewrite.
  EXPECT_GE(st.bad_crc, 1U);
  EXPECT_LE(st.bad_crc, 4U);
  ASSERT_GT(after.size(), 150U);
  EXPECT_GT(after.front().seq, before.back().seq);
  for (std::size_t k = 1; k < after.size(); ++k) ASSERT_GT(after[k].t_ns, after[k - 1].t_ns);
  std::printf("brown-out: %llu rewrites, %llu bad CRC frames, %zu samples after\n",
              static_cast<unsigned long long>(st.config_rewrites), static_cast<unsigned long long>(st.bad_crc),
              after.size());
}

TEST(Adis16448, BadFramesAreCountedNotDelivered) {
  Rig r;
  r.chip.pattern = indexed;
  ASSERT_EQ(r.imu->start(), IoStatus::ok) << r.imu->last_error();
  (void)r.run(500 * ms);
  r.chip.corrupt_bursts = 3;
  auto s = r.run(200 * ms);
  r.chip.zero_bursts = 2;
  auto s2 = r.run(200 * ms);
  r.chip.ones_bursts = 1;
  auto s3 = r.run(200 * ms);
  const auto st = r.imu->detailed_stats();
  EXPECT_EQ(st.bad_crc, 3U);
  EXPECT_EQ(st.all_zero_frames, 2U);
  EXPECT_EQ(st.all_one_frames, 1U);
  EXPECT_EQ(st.hal.rejected, 6U);
  EXPECT_EQ(st.hal.dropped, 0U);  // the slots were seen: rejected, not lost
  EXPECT_EQ(st.config_rewrites, 0U);  // each bad frame made a re-check, which found nothing
  for (const auto* v : {&s, &s2, &s3}) {
    for (const ImuSample& x : *v) {
      EXPECT_NEAR(x.accel_mps2[2], 1200 * 0.833e-3 * 9.80665, 1e-9);  // no garbage delivered
      EXPECT_LT(std::abs(static_cast<double>(x.t_ns - r.truth_ns(x))), 70.0 * us);
    }
  }
}

TEST(Adis16448, ReadErrorsThenReinitAfterBackoff) {
  Adis16448Config c;
  c.reinit_backoff_ns = 50 * ms;
  Rig r(c);
  ASSERT_EQ(r.imu->start(), IoStatus::ok) << r.imu->last_error();
  (void)r.run(200 * ms);
  r.chip.fail_transfers = 3;
  std::array<ImuSample, 1> out{};
  std::size_t n = 0;
  for (int i = 0; i < 3; ++i) {
    r.chip.script_edges_until(r.clock.now_ns() + 100 * ms);
    EXPECT_EQ(r.imu->read(out, n, 20 * ms), IoStatus::io_error);
    EXPECT_EQ(n, 0U);
  }
  auto s = r.run(500 * ms);
  const auto st = r.imu->detailed_stats();
  EXPECT_EQ(st.hal.read_errors, 3U);
  EXPECT_EQ(st.reinits, 1U);
  EXPECT_EQ(st.resets, 2U);
  EXPECT_GT(s.size(), 50U);
}

TEST(Adis16448, PollingWithoutDataReadyDeliversEachSampleOnce) {
  Rig r({}, false);
  r.chip.pattern = indexed;
  ASSERT_EQ(r.imu->start(), IoStatus::ok) << r.imu->last_error();
  const auto s = r.run(10'000 * ms, -1000 * us);
  ASSERT_GT(s.size(), 1900U);
  std::size_t gaps = 0;
  double worst = 0.0;
  for (std::size_t k = 1; k < s.size(); ++k) {
    ASSERT_GT(s[k].seq, s[k - 1].seq);
    ASSERT_NE(s[k].accel_mps2[0], s[k - 1].accel_mps2[0]);  // never the same sample twice
    if (s[k].seq != s[k - 1].seq + 1) ++gaps;
    if (s[k].t_ns > s.front().t_ns + 3000 * ms) {
      worst = std::max(worst, std::abs(static_cast<double>(s[k].t_ns - r.truth_ns(s[k]))));
    }
  }
  const auto st = r.imu->detailed_stats();
  EXPECT_EQ(gaps, 0U);
  EXPECT_GT(st.duplicates, 0U);
  EXPECT_NEAR(st.drift_ppm, 0.0, 5.0);
  // The envelope of (sample, read time) pairs finds the reads that came right after an update.
  EXPECT_LT(worst, 100.0 * us);
  std::printf("polling: %zu samples, %llu duplicate reads, worst |t - truth| %.1f us (period %.1f us)\n", s.size(),
              static_cast<unsigned long long>(st.duplicates), worst / 1e3, static_cast<double>(r.imu->period_ns()) / 1e3);
}

TEST(Adis16448, ReadAllocatesNothing) {
  for (const bool edges : {true, false}) {
    Rig r({}, edges);
    ASSERT_EQ(r.imu->start(), IoStatus::ok);
    (void)r.run(300 * ms);
    r.chip.script_edges_until(r.clock.now_ns() + 2000 * ms);
    std::array<ImuSample, 4> out{};
    std::size_t allocations = 0, got = 0;
    for (int i = 0; i < 200; ++i) {
      std::size_t n = 0;
      vio::rt::AllocGuard guard;
      (void)r.imu->read(out, n, 20 * ms);
      allocations += guard.allocations();
      got += n;
      r.clock.advance_ns(300 * us);
    }
    EXPECT_GT(got, 150U);
    EXPECT_EQ(allocations, 0U) << (edges ? "data-ready" : "poll");
  }
}

}  // namespace
