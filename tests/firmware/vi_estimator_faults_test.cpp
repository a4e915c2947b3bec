// Fault matrix, camera (issue 7): vio-sim corridor recordings with camera faults replayed through the
// pipeline with the visual-inertial estimator. For each: a pose for every IMU sample, the status
// telling the truth while vision is gone (inertial_only, never tracking), tracking back within a
// stated time once the fault ends, no reset, and the ATE within a stated bound.
#include <gtest/gtest.h>

#include <algorithm>

#include "fault_case_support.hpp"  // fault_table_row, format
#include "vi_replay_support.hpp"
#include "vio/firmware/visual_inertial_estimator.hpp"

namespace vio::firmware {
namespace {
using namespace test;

struct FaultRun {
  ReplayResult replay;
  VisualInertialEstimatorCounters counters;
};

FaultRun run_with_faults(const std::string& name, const std::string& faults) {
  tools::SimulationConfig c = tools::default_simulation_config();
  c.profile = "corridor";
  c.duration_s = 15.0;
  c.seed = 5;
  c.faults = tools::parse_fault_spec(faults);
  const fs::path dir = simulate(name, c);
  const core::ImuNoise noise = noise_of(dir);
  VisualInertialEstimatorConfig vc = replay_test_config();
  vc.static_init.window_s = 0.5;
  rt::LatestValue<StateSnapshot> state;
  VisualInertialEstimator vi(vc, noise, cam0_of(dir), state);
  FaultRun r{replay(dir, vi, state, noise), vi.counters()};
  print(faults.c_str(), r.replay);
  // Status transitions, for the log.
  EstimatorStatus last = EstimatorStatus::initialising;
  for (const PublishedPose& p : r.replay.poses) {
    if (p.status == last) continue;
    std::printf("  %.3f s: status %d\n", static_cast<double>(p.t_ns - r.replay.t_first_ns) * 1e-9, static_cast<int>(p.status));
    last = p.status;
  }
  fs::remove_all(dir);
  return r;
}

// Status of the published poses with sensor time in [a_s, b_s] from the dataset's start.
std::vector<EstimatorStatus> statuses(const ReplayResult& r, double a_s, double b_s) {
  std::vector<EstimatorStatus> out;
  for (const PublishedPose& p : r.poses) {
    const double t = static_cast<double>(p.t_ns - r.t_first_ns) * 1e-9;
    if (t >= a_s && t <= b_s) out.push_back(p.status);
  }
  return out;
}

// Seconds after t_s until the first tracking pose.
double time_to_tracking(const ReplayResult& r, double t_s) {
  for (const PublishedPose& p : r.poses) {
    const double t = static_cast<double>(p.t_ns - r.t_first_ns) * 1e-9;
    if (t >= t_s && p.status == EstimatorStatus::tracking) return t - t_s;
  }
  return 1e9;
}

void expect_common(const FaultRun& f, double max_ate_m) {
  const ReplayResult& r = f.replay;
  EXPECT_EQ(r.publisher.epochs, r.pipeline.imu_published);  // a pose for every IMU sample
  EXPECT_EQ(status_share(r.publisher, EstimatorStatus::lost), 0.0);
  EXPECT_EQ(f.counters.resets, 0U);
  EXPECT_GT(r.matched, 1000U);
  EXPECT_LT(r.ate_rmse_m, max_ate_m);
}

TEST(VisualInertialEstimatorFaults, BlackFramesForTwoSeconds) {
  const FaultRun f = run_with_faults("vio_fw_vi_black", "black=5-7");
  expect_common(f, 0.3);
  // While the frames are black nothing is observed: inertial_only (after the window's last
  // observations of the frames before 5 s have been used up by the time the next frame comes).
  const std::vector<EstimatorStatus> during = statuses(f.replay, 5.2, 7.0);
  ASSERT_FALSE(during.empty());
  EXPECT_EQ(std::count(during.begin(), during.end(), EstimatorStatus::tracking), 0);
  EXPECT_LT(time_to_tracking(f.replay, 7.0), 1.5);
  fault_table_row("camera: black frames 2 s (black=5-7)", "no tracking claimed in 5.2-7 s; never lost; no reset; tracking <= 1.5 s after; ATE < 0.3 m",
                  format("tracking poses in 5.2-7 s: %zu of %zu; tracking after %.2f s; ATE rmse %.3f m",
                         static_cast<std::size_t>(std::count(during.begin(), during.end(), EstimatorStatus::tracking)), during.size(),
                         time_to_tracking(f.replay, 7.0), f.replay.ate_rmse_m));
}

TEST(VisualInertialEstimatorFaults, HalfTheFramesDropped) {
  const FaultRun f = run_with_faults("vio_fw_vi_drop", "drop=0.5");
  expect_common(f, 0.3);
  EXPECT_GT(status_share(f.replay.publisher, EstimatorStatus::tracking), 0.5);
  fault_table_row("camera: 50 % frames dropped (drop=0.5)", "never lost; no reset; tracking > 50 %; ATE < 0.3 m",
                  format("tracking %.0f %%; ATE rmse %.3f m", 100 * status_share(f.replay.publisher, EstimatorStatus::tracking),
                         f.replay.ate_rmse_m));
}

TEST(VisualInertialEstimatorFaults, DarkSegment) {
  const FaultRun f = run_with_faults("vio_fw_vi_dark", "dark=5-8");
  expect_common(f, 0.3);
  EXPECT_LT(time_to_tracking(f.replay, 8.0), 1.5);
  fault_table_row("camera: 3 s dark segment (dark=5-8, gain x0.05)", "never lost; no reset; tracking <= 1.5 s after; ATE < 0.3 m",
                  format("tracking %.0f %%; tracking after %.2f s; ATE rmse %.3f m",
                         100 * status_share(f.replay.publisher, EstimatorStatus::tracking), time_to_tracking(f.replay, 8.0),
                         f.replay.ate_rmse_m));
}

TEST(VisualInertialEstimatorFaults, FrozenFramesForOneSecond) {
  // The images stop changing while the robot moves: vision and IMU disagree.
  const FaultRun f = run_with_faults("vio_fw_vi_freeze", "freeze=5-6");
  expect_common(f, 0.3);
  // Repeats are recognised (FrozenFrameDetector): dead reckoning, never "tracking" a still image.
  EXPECT_GE(f.counters.frames_frozen, 15U);
  const std::vector<EstimatorStatus> during = statuses(f.replay, 5.1, 6.0);
  ASSERT_FALSE(during.empty());
  EXPECT_EQ(std::count(during.begin(), during.end(), EstimatorStatus::tracking), 0);
  EXPECT_LT(time_to_tracking(f.replay, 6.0), 1.5);
  fault_table_row("camera: frozen frames 1 s (freeze=5-6)", "repeats recognised; no tracking claimed in 5.1-6 s; tracking <= 1.5 s after; ATE < 0.3 m",
                  format("%llu frozen frames; tracking poses in 5.1-6 s: %zu of %zu; tracking after %.2f s; ATE rmse %.3f m",
                         static_cast<unsigned long long>(f.counters.frames_frozen),
                         static_cast<std::size_t>(std::count(during.begin(), during.end(), EstimatorStatus::tracking)), during.size(),
                         time_to_tracking(f.replay, 6.0), f.replay.ate_rmse_m));
}

}  // namespace
}  // namespace vio::firmware
