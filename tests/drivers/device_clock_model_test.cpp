// DeviceClockModel on synthetic device/host pairs: a device clock with offset and drift, USB-like
// latency (a floor plus exponential jitter plus congestion bursts). The model must recover the
// floor line within tight bounds where a plain least-squares fit is biased by the mean latency.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>

#include "vio/drivers/device_clock/device_clock_model.hpp"

namespace vio::drivers {
namespace {

constexpr std::int64_t us = 1000;
constexpr std::int64_t s = 1'000'000'000;

struct Sim {
  double drift_ppm = 80.0;                  // device clock runs slow: host = d * (1 + drift) + off
  std::int64_t offset_ns = 123'456'789'000;
  std::int64_t floor_ns = 150 * us;         // least latency
  double jitter_mean_ns = 300.0 * us;       // exponential on top
  double burst_prob = 0.05;                 // some reports wait behind a busy bus
  double burst_ns = 4000.0 * us;
  std::mt19937_64 rng{42};

  // The true host instant of device time d (what to_host_ns should return, plus the floor).
  std::int64_t host_true(std::int64_t d) const {
    return d + offset_ns + std::llround(static_cast<double>(d) * drift_ppm * 1e-6);
  }
  std::int64_t latency() {
    std::exponential_distribution<double> e(1.0 / jitter_mean_ns);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    double l = static_cast<double>(floor_ns) + e(rng);
    if (u(rng) < burst_prob) l += burst_ns * u(rng);
    return std::llround(l);
  }
};

struct Errors {
  double max_abs_ns = 0.0;
  double mean_ns = 0.0;
};

// Runs rate_hz samples for duration; returns error stats of to_host_ns against host_true + floor
// after warmup.
Errors run(DeviceClockModel& m, Sim& sim, double rate_hz, std::int64_t duration_ns, std::int64_t warmup_ns,
           std::int64_t d0 = 5 * s) {
  const auto period = static_cast<std::int64_t>(1e9 / rate_hz);
  Errors e;
  std::size_t n = 0;
  for (std::int64_t d = d0; d < d0 + duration_ns; d += period) {
    m.observe(d, sim.host_true(d) + sim.latency());
    if (d - d0 < warmup_ns) continue;
    const double err = static_cast<double>(m.to_host_ns(d) - (sim.host_true(d) + sim.floor_ns));
    e.max_abs_ns = std::max(e.max_abs_ns, std::fabs(err));
    e.mean_ns += err;
    ++n;
  }
  e.mean_ns /= static_cast<double>(n);
  return e;
}

TEST(DeviceClockModel, TracksOffsetAndDriftUnderJitterAt200Hz) {
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    DeviceClockModel m;
    Sim sim;
    sim.rng.seed(seed);
    const Errors e = run(m, sim, 200.0, 60 * s, 5 * s);
    std::printf("seed %llu, 200 Hz, 80 ppm, jitter mean 300 us + 5%% bursts to 4 ms: max |err| %.1f us, "
                "mean %.1f us, drift %.2f ppm\n",
                static_cast<unsigned long long>(seed), e.max_abs_ns / 1e3, e.mean_ns / 1e3, m.drift_ppm());
    EXPECT_TRUE(m.has_drift());
    EXPECT_NEAR(m.drift_ppm(), 80.0, 1.0);
    EXPECT_LT(e.max_abs_ns, 25.0 * us) << "within 25 us of the latency floor after 5 s";
    EXPECT_LT(std::fabs(e.mean_ns), 10.0 * us);
  }
}

TEST(DeviceClockModel, NaiveMeanFitWouldBeBiasedByTheMeanLatency) {
  // The reason for the min filter: the mean latency here is ~450 us above the floor.
  Sim sim;
  double sum = 0.0;
  const int n = 20000;
  for (int k = 0; k < n; ++k) sum += static_cast<double>(sim.latency() - sim.floor_ns);
  EXPECT_GT(sum / n, 300.0 * us);
  DeviceClockModel m;
  Sim sim2;
  const Errors e = run(m, sim2, 200.0, 30 * s, 5 * s);
  EXPECT_LT(std::fabs(e.mean_ns), (sum / n) / 5.0) << "the envelope fit beats the mean by 5x at least";
}

TEST(DeviceClockModel, NegativeDriftAt1kHzWithoutBursts) {
  DeviceClockModel m;
  Sim sim;
  sim.drift_ppm = -35.0;
  sim.burst_prob = 0.0;
  sim.jitter_mean_ns = 100.0 * us;
  const Errors e = run(m, sim, 1000.0, 30 * s, 3 * s);
  EXPECT_NEAR(m.drift_ppm(), -35.0, 1.0);
  EXPECT_LT(e.max_abs_ns, 25.0 * us);
}

TEST(DeviceClockModel, CongestedStretchDoesNotPullTheLine) {
  // Three seconds in which every report is 2-6 ms late (a saturated hub): whole windows whose
  // minimum is high. The second pass must drop them.
  DeviceClockModel m;
  Sim sim;
  sim.burst_prob = 0.0;
  (void)run(m, sim, 200.0, 20 * s, 0);
  Sim congested = sim;
  congested.floor_ns = 2000 * us;
  congested.jitter_mean_ns = 1000.0 * us;
  std::int64_t d = 25 * s;
  for (; d < 28 * s; d += 5 * 1'000'000) m.observe(d, congested.host_true(d) + congested.latency());
  double worst = 0.0;
  for (; d < 29 * s; d += 5 * 1'000'000) {
    m.observe(d, sim.host_true(d) + sim.latency());
    worst = std::max(worst, std::fabs(static_cast<double>(m.to_host_ns(d) - (sim.host_true(d) + sim.floor_ns))));
  }
  std::printf("after 3 s of congestion: max |err| %.1f us, %llu minima discarded\n", worst / 1e3,
              static_cast<unsigned long long>(m.stats().minima_discarded));
  EXPECT_LT(worst, 20.0 * us);
  EXPECT_GT(m.stats().minima_discarded, 0U);
}

TEST(DeviceClockModel, WarmupUsesRunningMinimum) {
  DeviceClockModel m;
  EXPECT_FALSE(m.valid());
  m.observe(1 * s, 10 * s + 900 * us);
  ASSERT_TRUE(m.valid());
  EXPECT_EQ(m.to_host_ns(1 * s), 10 * s + 900 * us);
  m.observe(1 * s + 5'000'000, 10 * s + 5'000'000 + 200 * us);  // a less delayed one
  EXPECT_EQ(m.to_host_ns(1 * s), 10 * s + 200 * us);
  EXPECT_FALSE(m.has_drift());
  EXPECT_EQ(m.stats().resets, 0U) << "a lower point before the first fit is no clock jump";
}

TEST(DeviceClockModel, DeviceClockJumpRestartsTheModel) {
  DeviceClockModel m;
  Sim sim;
  sim.burst_prob = 0.0;
  (void)run(m, sim, 200.0, 10 * s, 0);
  ASSERT_TRUE(m.has_drift());
  // The device's clock jumps 50 ms ahead: its reports now look 50 ms early, impossible.
  const std::int64_t d = 15 * s + 50'000'000;
  EXPECT_FALSE(m.observe(d, sim.host_true(15 * s) + sim.floor_ns));
  EXPECT_EQ(m.stats().resets, 1U);
  EXPECT_FALSE(m.has_drift());
  EXPECT_EQ(m.to_host_ns(d), sim.host_true(15 * s) + sim.floor_ns);
  // And backwards device time, too.
  EXPECT_FALSE(m.observe(d - 1'000'000, sim.host_true(15 * s) + 5'000'000));
  EXPECT_EQ(m.stats().resets, 2U);
}

TEST(DeviceClockModel, RejectsBadConfiguration) {
  DeviceClockModelConfig c;
  c.windows = 1;
  EXPECT_THROW(DeviceClockModel{c}, std::invalid_argument);
  c = {};
  c.window_ns = 0;
  EXPECT_THROW(DeviceClockModel{c}, std::invalid_argument);
  c = {};
  c.max_drift_ppm = std::nan("");
  EXPECT_THROW(DeviceClockModel{c}, std::invalid_argument);
}

}  // namespace
}  // namespace vio::drivers
