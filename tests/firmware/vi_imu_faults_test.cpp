// Fault matrix, IMU (issue 7): vio-sim corridor recordings (cameras at 376x240) with IMU faults,
// replayed through the pipeline with the visual-inertial estimator. For each case: no hang, a pose
// for every IMU sample the pipeline handed on, the status truthful (never lost, tracking again within
// a stated time after the fault), the reset counter as stated, the ATE within a stated bound, and the
// published trajectory intact (increasing stamps, finite, unit quaternions).
#include <gtest/gtest.h>

#include <cmath>

#include "fault_case_support.hpp"
#include "vio/drivers/replay/euroc_dataset.hpp"

namespace vio::firmware {
namespace {
using namespace test;

struct ImuCase {
  FaultReplay f;
  VisualInertialEstimatorCounters counters;
  tools::SimulationStats injected;
  std::int64_t imu_period_ns = 0;
};

ImuCase run_imu_case(const std::string& name, const std::string& faults, double duration_s = 12.0,
                     const drivers::EurocDatasetOptions& options = {},
                     double speed = drivers::ReplayClockOptions::kMaxSpeed, double give_up_s = 600.0) {
  const tools::SimulationConfig c = fault_sim_config(faults, duration_s);
  const fs::path dir = fs::path(::testing::TempDir()) /
                       (name + "_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()));
  fs::remove_all(dir);
  ImuCase out;
  {
    tools::Simulator sim(c);
    out.imu_period_ns = sim.imu_period_ns();
    tools::EurocDatasetSink sink(dir, c);
    out.injected = sim.run(sink);
  }
  const core::ImuNoise noise = noise_of(dir);
  rt::LatestValue<StateSnapshot> state;
  VisualInertialEstimator vi(fault_vi_config(), noise, cam0_of(dir), state);
  FaultReplayOptions o;
  o.dataset = options;
  o.speed = speed;
  o.give_up_s = give_up_s;
  out.f = replay_faulty(dir, vi, state, noise, o);
  out.counters = vi.counters();
  print(faults.c_str(), out.f.r);
  print_transitions(out.f.r);
  fs::remove_all(dir);
  return out;
}

void expect_common(const ImuCase& c, double max_ate_m) {
  const ReplayResult& r = c.f.r;
  EXPECT_EQ(r.publisher.epochs, r.pipeline.imu_published) << "an epoch for every IMU sample";
  EXPECT_EQ(r.pipeline.imu_published, c.f.dataset_imu) << "every sample of the dataset reached the publisher";
  EXPECT_EQ(r.pipeline.imu_dropped, 0U);
  EXPECT_EQ(r.publisher.poses_not_queued, 0U);
  EXPECT_EQ(status_share(r.publisher, EstimatorStatus::lost), 0.0);
  EXPECT_EQ(broken_poses(r), 0U);
  EXPECT_GT(r.matched, 1000U);
  EXPECT_LT(r.ate_rmse_m, max_ate_m);
}

// The largest jump of the published position between consecutive poses at most two IMU periods
// apart (across an IMU gap the robot really moves; within the stream the output frame must stay
// continuous, also through a reset: the estimator restarts from the last good state).
double max_position_step_m(const ReplayResult& r) {
  double m = 0.0;
  for (std::size_t k = 1; k < r.poses.size(); ++k) {
    if (r.poses[k - 1].status == EstimatorStatus::initialising) continue;
    if (r.poses[k].t_ns - r.poses[k - 1].t_ns > 10 * kMs) continue;
    double d2 = 0.0;
    for (int i = 0; i < 3; ++i) {
      const double d = r.poses[k].p_w_m[static_cast<std::size_t>(i)] - r.poses[k - 1].p_w_m[static_cast<std::size_t>(i)];
      d2 += d * d;
    }
    m = std::max(m, std::sqrt(d2));
  }
  return m;
}

TEST(VisualInertialImuFaults, Gap50ms) {
  const ImuCase c = run_imu_case("vio_fw_vi_imu_gap50", "imu_gap=5-5.05");
  expect_common(c, 0.3);
  // The gap is the only hole in the poses: 50 ms plus one period.
  const double gap = max_pose_gap_s(c.f.r);
  EXPECT_GE(gap, 0.05);
  EXPECT_LE(gap, 0.05 + 2e-9 * static_cast<double>(c.imu_period_ns));
  EXPECT_EQ(c.counters.resets, 0U) << "a 50 ms gap fits the smoother's IMU buffer";
  const double back = seconds_to_tracking(c.f.r, 5.05);
  EXPECT_LT(back, 1.0);
  fault_table_row("IMU gap 50 ms (imu_gap=5-5.05)",
                  "pose per sample; no reset; never lost; tracking <= 1 s after; ATE < 0.3 m",
                  format("pose gap %.3f s; tracking after %.2f s; ", gap, back) + vi_measured(c.f, c.counters.resets));
}

TEST(VisualInertialImuFaults, Gap1s) {
  // Paced at 2x real time (Gap1sAtMaxSpeed below replays the same gap at max speed). Paced means
  // the result depends on keeping up with the clock: not meaningful in a sanitizer build.
#if defined(__SANITIZE_THREAD__) || defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "paced replay: timing-dependent, measured in the release preset";
#endif
  const ImuCase c = run_imu_case("vio_fw_vi_imu_gap1s", "imu_gap=5-6", 12.0, {}, 2.0);
  expect_common(c, 0.5);
  const double gap = max_pose_gap_s(c.f.r);
  EXPECT_GE(gap, 1.0);
  EXPECT_LE(gap, 1.0 + 2e-9 * static_cast<double>(c.imu_period_ns));
  // A second without IMU is longer than the smoother bridges (max_imu_gap_s): at most one counted
  // restart from the dead-reckoned pose, with a continuous output frame.
  EXPECT_LE(c.counters.resets, 1U);
  const double back = seconds_to_tracking(c.f.r, 6.0);
  EXPECT_LT(back, 2.0);
  const double step = max_position_step_m(c.f.r);
  // The first frame after the gap corrects the dead-reckoned pose (measured ~0.1 m); a jump of the
  // output frame would be metres.
  EXPECT_LT(step, 0.3) << "the output frame jumps";
  fault_table_row("IMU gap 1 s (imu_gap=5-6)",
                  "pose per sample; <= 1 reset; never lost; tracking <= 2 s after; position step < 0.3 m; ATE < 0.5 m",
                  format("pose gap %.3f s; tracking after %.2f s; max step %.3f m; ", gap, back, step) +
                      vi_measured(c.f, c.counters.resets));
}

// Max speed across a 1 s IMU gap: longer than ReplayCamera's buffers (8 x 50 ms) + the IMU lead
// (100 ms). It used to deadlock (the frames inside the gap held every camera buffer while the IMU
// waited for the camera); ReplayImu now lets the first sample after a gap out while a camera waits
// on a frame inside it.
TEST(VisualInertialImuFaults, Gap1sAtMaxSpeed) {
  // A hang is a replay that does not end: 3-5 s wall in the release build, 10-20x that under a
  // sanitizer (an ASan run beside another test once took 41 s).
#if defined(__SANITIZE_THREAD__) || defined(__SANITIZE_ADDRESS__)
  constexpr double kGiveUpS = 600.0;
#else
  constexpr double kGiveUpS = 60.0;
#endif
  const ImuCase c = run_imu_case("vio_fw_vi_imu_gap1s_max", "imu_gap=5-6", 12.0, {}, drivers::ReplayClockOptions::kMaxSpeed,
                                 kGiveUpS);
  ASSERT_EQ(c.f.r.pipeline.imu_published, c.f.dataset_imu) << "the replay hung in the IMU gap";
  // At max speed the frames inside the gap reach the smoother with the first sample after it: the
  // interval spans the 1 s hole and is refused (max_imu_gap_s), not bridged by one held sample.
  expect_common(c, 0.5);
  EXPECT_EQ(c.counters.imu_breaks, 1U);
  EXPECT_EQ(c.counters.resets, 1U);
  const double back = seconds_to_tracking(c.f.r, 6.0);
  EXPECT_LT(back, 2.0);
  const double step = max_position_step_m(c.f.r);
  EXPECT_LT(step, 0.3) << "the output frame jumps";
  fault_table_row("IMU gap 1 s at max speed (imu_gap=5-6, lossless replay)",
                  "no hang; interval across the hole refused, 1 reset; tracking <= 2 s after; position step < 0.3 m; "
                  "ATE < 0.5 m",
                  format("tracking after %.2f s; max step %.3f m; ", back, step) + vi_measured(c.f, c.counters.resets));
}

TEST(VisualInertialImuFaults, SaturatedReadings) {
  // 200 ms at full scale, sign alternating per sample: a shock beyond the IMU's range. The samples
  // at full scale are left out (estimator and publisher), which is a 200 ms hole: dead reckoning
  // across it, then one counted restart at the first frame after it with a moving start's priors.
  const ImuCase c = run_imu_case("vio_fw_vi_imu_sat", "imu_saturate=5-5.2");
  const ReplayResult& r = c.f.r;
  expect_common(c, 0.5);
  EXPECT_LT(max_pose_gap_s(r), 0.0051) << "a pose per sample, saturated ones included";
  const double rate_hz = 1e9 / static_cast<double>(c.imu_period_ns);
  EXPECT_NEAR(static_cast<double>(c.counters.imu_saturated), 0.2 * rate_hz, 1.5) << "every clipped sample left out";
  EXPECT_EQ(c.counters.imu_breaks, 1U);
  EXPECT_EQ(c.counters.resets, 1U);
  EXPECT_EQ(count_status(statuses_in(r, 5.0, 5.2), EstimatorStatus::tracking), 0U)
      << "tracking claimed over samples that are no measurements";
  const double step = max_position_step_m(r);
  EXPECT_LT(step, 0.3) << "the output frame jumps";
  const double back = seconds_to_tracking(r, 5.2);
  EXPECT_LT(back, 2.0);
  const std::vector<EstimatorStatus> after = statuses_in(r, 5.2, 12.0);
  const double tracking_after = after.empty() ? 0.0 : static_cast<double>(count_status(after, EstimatorStatus::tracking)) /
                                                          static_cast<double>(after.size());
  EXPECT_GT(tracking_after, 0.7);
  fault_table_row("IMU saturated 200 ms (imu_saturate=5-5.2)",
                  "clipped samples left out, pose per sample, never tracking over them; 1 reset; tracking <= 2 s after, "
                  "> 70 % after; position step < 0.3 m; ATE < 0.5 m",
                  format("%llu samples left out; tracking after %.2f s, %.0f %% of the poses after; max step %.3f m; ",
                         static_cast<unsigned long long>(c.counters.imu_saturated), back, 100 * tracking_after, step) +
                      vi_measured(c.f, c.counters.resets));
}

TEST(VisualInertialImuFaults, StuckGyroAxis) {
  // The gyro's z axis repeats one reading for 3 s (a stuck channel; its value is plausible, so
  // nothing can flag it sample by sample). On this corridor the yaw rate is small and vision
  // constrains the rotation: measured ATE 0.039 m, as in the clean-IMU cases. Asserted: no reset,
  // never lost, tracking through it, the ATE within the clean cases' bound.
  const ImuCase c = run_imu_case("vio_fw_vi_imu_stuck", "imu_stuck=5-8");
  const ReplayResult& r = c.f.r;
  expect_common(c, 0.3);
  EXPECT_EQ(c.counters.resets, 0U);
  EXPECT_LT(max_pose_gap_s(r), 0.0051);
  const double step = max_position_step_m(r);
  EXPECT_LT(step, 0.3) << "the output frame jumps";
  const std::vector<EstimatorStatus> during = statuses_in(r, 5.0, 8.0);
  const double tracking_during = during.empty() ? 0.0 : static_cast<double>(count_status(during, EstimatorStatus::tracking)) /
                                                            static_cast<double>(during.size());
  EXPECT_GT(tracking_during, 0.7);
  fault_table_row("IMU gyro z axis stuck 3 s (imu_stuck=5-8)",
                  "no reset; never lost; tracking > 70 % during it; position step < 0.3 m; ATE < 0.3 m",
                  format("tracking %.0f %% of the poses during it; max step %.3f m; ", 100 * tracking_during, step) +
                      vi_measured(c.f, c.counters.resets));
}

TEST(VisualInertialImuFaults, DuplicatedOutOfOrderAndJumpingStamps) {
  drivers::EurocDatasetOptions skip;
  skip.csv.on_bad_timestamp = drivers::EurocBadTimestamp::skip;
  const ImuCase c = run_imu_case("vio_fw_vi_imu_ts", "dup_ts=0.01,ooo_ts=0.01,jump_ts=0.005", 12.0, skip);
  const std::uint64_t injected = c.injected.imu_dup_ts + c.injected.imu_ooo_ts + c.injected.imu_jump_ts;
  ASSERT_GE(c.injected.imu_dup_ts, 3U);
  ASSERT_GE(c.injected.imu_ooo_ts, 3U);
  ASSERT_GE(c.injected.imu_jump_ts, 2U);
  expect_common(c, 0.3);
  EXPECT_EQ(c.f.imu.rejected, injected) << "every bad row skipped and counted";
  EXPECT_EQ(c.f.dataset_imu, c.injected.imu_rows - injected);
  EXPECT_EQ(c.f.r.pipeline.out_of_order, 0U);
  EXPECT_EQ(c.counters.resets, 0U);
  // A skipped row leaves its own instant out: never more than two periods between poses.
  EXPECT_LE(max_pose_gap_s(c.f.r), 2e-9 * static_cast<double>(c.imu_period_ns) + 1e-6);
  EXPECT_GT(status_share(c.f.r.publisher, EstimatorStatus::tracking), 0.7);
  fault_table_row("IMU stamps duplicated / out of order / jumping (dup_ts=0.01,ooo_ts=0.01,jump_ts=0.005, skip mode)",
                  "bad rows skipped and counted; pose per accepted sample; no reset; tracking > 70 %; ATE < 0.3 m",
                  format("injected %zu dup, %zu ooo, %zu jump; rejected %llu; max pose gap %.3f s; ", c.injected.imu_dup_ts,
                         c.injected.imu_ooo_ts, c.injected.imu_jump_ts, static_cast<unsigned long long>(c.f.imu.rejected),
                         max_pose_gap_s(c.f.r)) +
                      vi_measured(c.f, c.counters.resets));
}

}  // namespace
}  // namespace vio::firmware
