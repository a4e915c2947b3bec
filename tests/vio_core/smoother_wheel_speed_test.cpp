// The wheel-speed factor in the monocular smoother on a wheeled robot (estimator_scenario.hpp with
// ground_vehicle: straights and 180-degree turns on a flat floor, the IMU 15 cm ahead of and 10 cm
// above the axle): on a steady drive the accelerometer sees little to fix monocular scale by; the
// measured forward speed fixes it. Also: a wrong wheel scale drags the trajectory's scale with it
// (the factor is active, and pulls the right way), a hole in the wheel feed leaves those states
// without the factor and nothing else, and a bad configuration is refused naming the field.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <random>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "estimator_scenario.hpp"
#include "vio/core/estimator/sliding_window_smoother.hpp"

namespace vio::core {
namespace {

struct WheelFeed {
  bool enabled = true;          // fed to the smoother at all
  double truth_scale = 1.0;     // reported speed = truth_scale * true speed + noise
  double sigma_mps = 0.02;
  int64_t period_ns = 20'000'000;  // 50 Hz
  int64_t gap_begin_ns = -1;    // no measurement in [gap_begin, gap_end)
  int64_t gap_end_ns = -1;
  unsigned seed = 1;
};

struct WheelRunResult {
  double position_rms_m = 0.0;    // newest state at every update, against the truth (start from truth)
  double final_position_error_m = 0.0;
  double speed_ratio = 0.0;       // sum |v_est| / sum |v_true| of the newest states after the first 2 s
  int updates = 0;
  int rejected = 0;
  int refused_wheel = 0;
  // Updates whose every window state had a wheel-speed factor, before the gap; updates with the
  // newest state inside the gap (50 ms from its ends) and one without the factor among them.
  int covered_before_gap = 0, uncovered_before_gap = 0;
  int in_gap = 0, in_gap_missing = 0;
};

SmootherConfig ground_config(const test::ScenarioOptions& o, bool non_holonomic, bool wheel_speed) {
  SmootherConfig c;
  c.time_budget_ms = 1e9;  // deterministic whatever the build's speed (sanitizers, qemu)
  c.non_holonomic.enabled = non_holonomic;
  c.non_holonomic.forward_i = Eigen::Vector3d::UnitX();
  c.non_holonomic.up_i = Eigen::Vector3d::UnitZ();
  c.non_holonomic.p_i_v_m = o.ground.p_i_v_m;
  c.wheel_speed.enabled = wheel_speed;
  return c;
}

// A steady drive: 10 s straights at a constant 1 m/s, 3 s turns; 100 tracked features.
test::ScenarioOptions ground_scenario(unsigned seed) {
  test::ScenarioOptions o;
  o.ground_vehicle = true;
  o.seed = seed;
  o.max_features = 100;
  o.ground.straight_s = 10.0;
  o.ground.speed_variation = 0.0;
  o.ground.duration_s = 16.0;
  return o;
}

WheelRunResult run(const test::ScenarioOptions& o, const SmootherConfig& cfg, const WheelFeed& feed, double duration_s = 14.0) {
  test::Scenario sc(o);
  SlidingWindowSmoother sm(cfg, sc.noise(), sc.cam0());
  std::mt19937 rng(feed.seed);
  std::normal_distribution<double> gauss(0.0, feed.sigma_mps);
  const int64_t dt_imu = 5'000'000, dt_cam = 50'000'000;
  const int64_t t0 = 1'000'000'000;
  WindowState x0 = sc.truth(t0);
  x0.bias = ImuBias{};  // unknown biases
  WheelRunResult r;
  double sq_sum = 0.0, speed_est = 0.0, speed_true = 0.0;
  for (int64_t t = t0 - 200'000'000; t <= t0 + static_cast<int64_t>(duration_s * 1e9); t += dt_imu) {
    EXPECT_TRUE(sm.add_imu(sc.imu(t)));
    const bool in_gap = t >= feed.gap_begin_ns && t < feed.gap_end_ns;
    if (feed.enabled && t % feed.period_ns == 0 && !in_gap) {
      const double v = feed.truth_scale * sc.ground().speed(static_cast<double>(t) * 1e-9) + gauss(rng);
      if (!sm.add_wheel_speed({t, v})) ++r.refused_wheel;
    }
    if (t == t0) {
      // A moving start: the velocity known to 0.3 m/s only (scale has to come from the drive).
      Matrix15d P = test::scenario_initial_covariance();
      P.block<3, 3>(kVel, kVel) = 0.3 * 0.3 * Eigen::Matrix3d::Identity();
      EXPECT_TRUE(sm.initialize(x0, P));
    }
    // Each frame one camera period after it was taken (the wheel speeds then bracket it).
    if (t > t0 + dt_cam && (t - t0) % dt_cam == 0) {
      const SmootherUpdate u = sm.add_frame(sc.frame(t - dt_cam));
      if (u.rejection != FrameRejection::kNone) {
        ++r.rejected;
        continue;
      }
      ++r.updates;
      const WindowState& est = sm.newest();
      const WindowState truth = sc.truth(est.nav.t_ns);
      sq_sum += (est.nav.p_w - truth.nav.p_w).squaredNorm();
      if (est.nav.t_ns - t0 > 2'000'000'000) {
        speed_est += est.nav.v_w.norm();
        speed_true += truth.nav.v_w.norm();
      }
      const int64_t tn = est.nav.t_ns;
      // The window at the solve (one frame more than now when one was marginalised or dropped after).
      const int solved = sm.frames() + (u.marginalized_oldest || u.dropped_frame ? 1 : 0);
      if (feed.gap_begin_ns >= 0 && tn < feed.gap_begin_ns) {
        (u.wheel_speed_states == solved ? r.covered_before_gap : r.uncovered_before_gap) += 1;
      }
      if (tn > feed.gap_begin_ns + 50'000'000 && tn < feed.gap_end_ns - 50'000'000) {
        ++r.in_gap;
        if (u.wheel_speed_states < solved) ++r.in_gap_missing;
      }
    }
  }
  const WindowState& est = sm.newest();
  r.final_position_error_m = (est.nav.p_w - sc.truth(est.nav.t_ns).nav.p_w).norm();
  r.position_rms_m = std::sqrt(sq_sum / std::max(r.updates, 1));
  r.speed_ratio = speed_est / std::max(speed_true, 1e-9);
  std::printf("seed %u nhc %d wheel %d (x%.2f): position RMS %.3f m, final %.3f m, speed ratio %.3f, %d updates\n", o.seed,
              cfg.non_holonomic.enabled ? 1 : 0, cfg.wheel_speed.enabled ? 1 : 0, feed.truth_scale, r.position_rms_m,
              r.final_position_error_m, r.speed_ratio, r.updates);
  return r;
}

// The non-holonomic-only run of a seed, shared by the tests that compare against it (each run takes
// most of a second in release).
const WheelRunResult& non_holonomic_only(unsigned seed) {
  static std::map<unsigned, WheelRunResult> runs;
  auto it = runs.find(seed);
  if (it == runs.end()) {
    const test::ScenarioOptions o = ground_scenario(seed);
    WheelFeed none;
    none.enabled = false;
    it = runs.emplace(seed, run(o, ground_config(o, true, false), none)).first;
  }
  return it->second;
}

// Measured (x86-64 release, 14 s from a moving start, position RMS of the newest state, m):
//   seed:            1     2     3     4     5     6     7     8     9     10    11    12
//   non-holonomic  0.085 0.073 0.195 0.078 0.120 0.253 0.076 0.171 0.231 0.092 0.113 0.094
//   + wheel speed  0.051 0.036 0.048 0.032 0.020 0.057 0.025 0.059 0.040 0.051 0.013 0.043
// (1.7x to 8.7x better, 3.3x on the mean). The scale (mean speed ratio) without the wheel 0.95-1.04,
// with it 0.988-1.000. Asserted on seeds 7 and 8 (0.084 vs 0.247 m summed, ratio 0.34): the sum
// with the wheel below 0.6 of the sum without (the worst pair of the twelve seeds: 0.55), each run
// with it under 0.1 m and its scale within 2 %.
TEST(SmootherWheelSpeed, FixesTheScaleOfAMonocularDrive) {
  double sum_without = 0.0, sum_with = 0.0;
  for (const unsigned seed : {7U, 8U}) {
    const test::ScenarioOptions o = ground_scenario(seed);
    const WheelRunResult& nhc_only = non_holonomic_only(seed);
    const WheelRunResult with_wheel = run(o, ground_config(o, true, true), WheelFeed{});
    EXPECT_EQ(nhc_only.rejected, 0);
    EXPECT_EQ(with_wheel.rejected, 0);
    EXPECT_EQ(with_wheel.refused_wheel, 0);
    EXPECT_LT(with_wheel.position_rms_m, 0.1) << "seed " << seed;
    EXPECT_NEAR(with_wheel.speed_ratio, 1.0, 0.02) << "seed " << seed;
    sum_without += nhc_only.position_rms_m;
    sum_with += with_wheel.position_rms_m;
  }
  EXPECT_LT(sum_with, 0.6 * sum_without);
}

// Without the non-holonomic rows (a skid-steered robot): the forward row alone. Seed 7, measured:
// 0.034 m (0.076 m with the non-holonomic factor only, 0.069 m with neither).
TEST(SmootherWheelSpeed, WorksWithoutTheNonHolonomicFactor) {
  const test::ScenarioOptions o = ground_scenario(7);
  const WheelRunResult wheel_only = run(o, ground_config(o, false, true), WheelFeed{});
  EXPECT_EQ(wheel_only.refused_wheel, 0);
  EXPECT_LT(wheel_only.position_rms_m, 0.6 * non_holonomic_only(7).position_rms_m);
  EXPECT_NEAR(wheel_only.speed_ratio, 1.0, 0.02);
}

// Wheels reporting 1.3x the true speed with the calibration's scale left at 1: the estimated speed
// follows the wheels (measured: speed ratio 1.336, position RMS 1.89 m; slightly beyond 1.3 as the
// IMU's inconsistent accelerations go into the biases), which shows the factor acts and with the
// right sign; the calibration's scale = 1 / 1.3 undoes it (0.996, 0.023 m).
TEST(SmootherWheelSpeed, AWrongWheelScaleDragsTheTrajectoryScale) {
  const test::ScenarioOptions o = ground_scenario(7);
  WheelFeed fast;
  fast.truth_scale = 1.3;
  const WheelRunResult wrong = run(o, ground_config(o, true, true), fast);
  SmootherConfig calibrated = ground_config(o, true, true);
  calibrated.wheel_speed.scale = 1.0 / 1.3;
  const WheelRunResult right = run(o, calibrated, fast);
  EXPECT_EQ(wrong.rejected, 0);
  EXPECT_GT(wrong.speed_ratio, 1.2);
  EXPECT_LT(wrong.speed_ratio, 1.45);
  EXPECT_NEAR(right.speed_ratio, 1.0, 0.02);
  EXPECT_LT(right.position_rms_m, 0.1);
}

// A 2 s hole in the feed (> max_gap_s): the states inside it have no wheel-speed factor, the
// smoother goes on (no rejection, no refused measurement), and the drive stays better than with the
// non-holonomic factor alone.
TEST(SmootherWheelSpeed, AHoleInTheFeedLeavesThoseStatesWithoutTheFactor) {
  const test::ScenarioOptions o = ground_scenario(7);
  WheelFeed holed;
  holed.gap_begin_ns = 6'000'000'000;
  holed.gap_end_ns = 8'000'000'000;
  const WheelRunResult r = run(o, ground_config(o, true, true), holed);
  EXPECT_EQ(r.rejected, 0);
  EXPECT_EQ(r.refused_wheel, 0);
  EXPECT_GT(r.covered_before_gap, 80) << "every state covered before the hole";
  EXPECT_EQ(r.uncovered_before_gap, 0);
  EXPECT_GT(r.in_gap, 30);
  EXPECT_EQ(r.in_gap_missing, r.in_gap) << "the newest state inside the hole has no wheel speed";
  EXPECT_LT(r.position_rms_m, non_holonomic_only(7).position_rms_m);
}

TEST(SmootherWheelSpeed, FeedIsCheckedAndResetClearsIt) {
  const test::Scenario sc(ground_scenario(7));
  SmootherConfig off;
  SlidingWindowSmoother disabled(off, sc.noise(), sc.cam0());
  EXPECT_FALSE(disabled.add_wheel_speed({1'000'000'000, 1.0})) << "factor disabled: nothing to use it for";
  const SmootherConfig on = ground_config(sc.options(), false, true);
  SlidingWindowSmoother sm(on, sc.noise(), sc.cam0());
  EXPECT_TRUE(sm.add_wheel_speed({1'000'000'000, 1.0}));
  EXPECT_FALSE(sm.add_wheel_speed({1'000'000'000, 1.0})) << "not newer";
  EXPECT_FALSE(sm.add_wheel_speed({900'000'000, 1.0})) << "older";
  EXPECT_FALSE(sm.add_wheel_speed({1'020'000'000, std::numeric_limits<double>::quiet_NaN()}));
  EXPECT_TRUE(sm.add_wheel_speed({1'020'000'000, 1.1}));
  EXPECT_EQ(sm.wheel_speed_buffer().size(), 2U);
  test::Scenario imu(sc.options());
  for (int64_t t = 0; t <= 1'000'000'000; t += 5'000'000) sm.add_imu(imu.imu(t));
  ASSERT_TRUE(sm.initialize(sc.truth(1'000'000'000), test::scenario_initial_covariance()));
  EXPECT_EQ(sm.wheel_speed_buffer().size(), 2U) << "initialize keeps them (a dynamic start is in the past)";
  sm.reset();
  EXPECT_TRUE(sm.wheel_speed_buffer().empty());
  EXPECT_TRUE(sm.add_wheel_speed({10'000'000, 0.5})) << "a restarted feed is taken after reset";
}

TEST(SmootherWheelSpeed, RejectsABadConfigurationNamingTheField) {
  const test::Scenario sc(ground_scenario(7));
  auto message = [&sc](const SmootherConfig& c) -> std::string {
    try {
      SlidingWindowSmoother sm(c, sc.noise(), sc.cam0());
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  const SmootherConfig good = ground_config(sc.options(), false, true);
  EXPECT_EQ(message(good), "");
  SmootherConfig c = good;
  c.wheel_speed.sigma_mps = -0.05;
  EXPECT_NE(message(c).find("wheel_speed: sigma_mps"), std::string::npos) << message(c);
  c = good;
  c.wheel_speed.max_gap_s = 0.0;
  EXPECT_NE(message(c).find("wheel_speed: max_gap_s"), std::string::npos) << message(c);
  c = good;
  c.wheel_speed.scale = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(message(c).find("wheel_speed: scale"), std::string::npos) << message(c);
  c = good;
  c.wheel_speed.scale = std::numeric_limits<double>::infinity();
  EXPECT_NE(message(c).find("wheel_speed: scale"), std::string::npos) << message(c);
  c = good;
  c.non_holonomic.forward_i = Eigen::Vector3d(0.0, 2.0, 0.0);  // not unit; the non-holonomic factor is off
  EXPECT_NE(message(c).find("wheel_speed: non_holonomic.forward_i"), std::string::npos) << message(c);
  c.wheel_speed.enabled = false;
  EXPECT_EQ(message(c), "") << "neither factor uses the geometry";
}

}  // namespace
}  // namespace vio::core
