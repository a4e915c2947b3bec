// The smoother on the synthetic scenario of estimator_scenario.hpp: it must stay close to the truth
// where IMU dead reckoning from the same start drifts away, in mono and stereo, with a bounded window.
#include <array>
#include <cstdio>

#include <gtest/gtest.h>

#include "estimator_scenario.hpp"
#include "vio/core/estimator/sliding_window_smoother.hpp"
#include "vio/core/imu/imu_propagator.hpp"

namespace vio::core {
namespace {

struct RunResult {
  double final_position_error_m = 0.0;
  double max_position_error_m = 0.0;
  double final_rotation_error_deg = 0.0;
  double final_velocity_error_mps = 0.0;
  double dead_reckoning_error_m = 0.0;
  int max_frames = 0;
  int min_observed = 1 << 30;
  int marginalized = 0;
  int dropped = 0;
  double mean_solve_ms = 0.0;
  double mean_iterations = 0.0;
  Eigen::Vector3d final_gyro_bias = Eigen::Vector3d::Zero();
  Eigen::Vector3d final_accel_bias = Eigen::Vector3d::Zero();
  double nees_position = 0.0;  // of the final state
  double time_offset_s = 0.0;  // the smoother's final td and its sigma
  double time_offset_sigma_s = 0.0;
  double time_offset_settled_s = -1.0;  // since the start, when td came within 2 ms of the truth for good
  double max_abs_time_offset_s = 0.0;   // over every update
  std::uint64_t time_offset_clamps = 0;
  // The extrinsic the smoother ended with, against the truth: angle and distance.
  double extrinsic_rotation_error_deg = 0.0;
  double extrinsic_translation_error_m = 0.0;
  Eigen::Matrix<double, 6, 1> extrinsic_sigma = Eigen::Matrix<double, 6, 1>::Zero();
  std::array<int, 5> stops{};  // updates by SolveStop
};

// The calibration the smoother is given: the scenario's with cam0's T_i_c turned by R_err and moved
// by dt_err_m in the body frame (the stereo rig moves with it).
struct ExtrinsicError {
  Eigen::Matrix3d R_err = Eigen::Matrix3d::Identity();
  Eigen::Vector3d dt_err_m = Eigen::Vector3d::Zero();
};

RunResult run(test::ScenarioOptions o, double duration_s, SmootherConfig cfg = {}, const ExtrinsicError& err = {}) {
  // The per-update time budget would make the result depend on the machine's speed (a sanitizer
  // build runs 10x slower): lifted here, tested on its own below.
  cfg.time_budget_ms = 1e9;
  test::Scenario sc(o);
  CameraCalibration cam0 = sc.cam0(), cam1 = sc.cam1();
  const Eigen::Isometry3d T_c0_c1 = cam0.T_i_c.inverse() * cam1.T_i_c;
  cam0.T_i_c.linear() = err.R_err * cam0.T_i_c.linear();
  cam0.T_i_c.translation() += err.dt_err_m;
  cam1.T_i_c = cam0.T_i_c * T_c0_c1;
  SlidingWindowSmoother sm(cfg, sc.noise(), cam0, o.stereo ? &cam1 : nullptr);
  const int64_t dt_imu = 5'000'000, dt_cam = 50'000'000;
  const int64_t t0 = 1'000'000'000;
  WindowState x0 = sc.truth(t0);
  x0.bias = ImuBias{};  // unknown biases: the estimator has to find them
  // IMU-only dead reckoning from the same start, for comparison.
  NavState dr = x0.nav;
  ImuMeasurement prev;
  bool have_prev = false;
  RunResult r;
  double solve_ms = 0.0;
  int iterations = 0;
  int updates = 0;
  for (int64_t t = t0 - 200'000'000; t <= t0 + static_cast<int64_t>(duration_s * 1e9); t += dt_imu) {
    const ImuMeasurement m = sc.imu(t);
    EXPECT_TRUE(sm.add_imu(m));
    if (t >= t0 && have_prev && t > t0) {
      // Euler step with the (unknown-to-it) zero bias, as the publisher would without vision.
      const double dt = 1e-9 * static_cast<double>(t - prev.t_ns);
      const Eigen::Vector3d a_w = dr.R_w_i * prev.accel_mps2 + standard_gravity_w();
      dr.p_w += dr.v_w * dt + 0.5 * a_w * dt * dt;
      dr.v_w += a_w * dt;
      dr.R_w_i = so3_normalized(dr.R_w_i * so3_exp(prev.gyro_rps * dt));
    }
    prev = m;
    have_prev = true;
    if (t == t0) {
      EXPECT_TRUE(sm.initialize(x0, test::scenario_initial_covariance()));
    }
    // Each frame one camera period after it was taken, so the IMU covers it whatever its stamp's offset.
    if (t > t0 + dt_cam && (t - t0) % dt_cam == 0) {
      const SmootherUpdate u = sm.add_frame(sc.frame(t - dt_cam));
      EXPECT_EQ(u.rejection, FrameRejection::kNone);
      solve_ms += u.solve_ms;
      iterations += u.iterations;
      r.stops[static_cast<std::size_t>(u.stop)] += 1;
      ++updates;
      r.max_frames = std::max(r.max_frames, sm.frames());
      if (t - t0 > 2'000'000'000) r.min_observed = std::min(r.min_observed, u.observed_landmarks);
      r.marginalized += u.marginalized_oldest ? 1 : 0;
      r.dropped += u.dropped_frame ? 1 : 0;
      const WindowState truth = sc.truth(sm.newest().nav.t_ns);
      r.max_position_error_m = std::max(r.max_position_error_m, (sm.newest().nav.p_w - truth.nav.p_w).norm());
      r.max_abs_time_offset_s = std::max(r.max_abs_time_offset_s, std::abs(sm.time_offset_s()));
      const bool settled = std::abs(sm.time_offset_s() - o.camera_time_offset_s) < 2e-3;
      if (!settled) {
        r.time_offset_settled_s = -1.0;
      } else if (r.time_offset_settled_s < 0.0) {
        r.time_offset_settled_s = static_cast<double>(t - t0) * 1e-9;
      }
    }
  }
  const WindowState& est = sm.newest();
  const WindowState truth = sc.truth(est.nav.t_ns);
  const Eigen::Vector3d dp = est.nav.p_w - truth.nav.p_w;
  r.final_position_error_m = dp.norm();
  r.final_rotation_error_deg = so3_log(truth.nav.R_w_i.transpose() * est.nav.R_w_i).norm() * 180.0 / M_PI;
  r.final_velocity_error_mps = (est.nav.v_w - truth.nav.v_w).norm();
  r.dead_reckoning_error_m = (dr.p_w - sc.truth(prev.t_ns).nav.p_w).norm();
  r.mean_solve_ms = solve_ms / std::max(updates, 1);
  r.mean_iterations = static_cast<double>(iterations) / std::max(updates, 1);
  r.final_gyro_bias = est.bias.gyro_rps;
  r.final_accel_bias = est.bias.accel_mps2;
  r.nees_position = dp.dot(sm.newest_covariance().block<3, 3>(kPos, kPos).inverse() * dp);
  r.time_offset_s = sm.time_offset_s();
  r.time_offset_sigma_s = sm.time_offset_sigma_s();
  r.time_offset_clamps = sm.time_offset_clamps();
  const Eigen::Isometry3d& T_est = sm.camera_extrinsic();
  r.extrinsic_rotation_error_deg =
      so3_log(sc.cam0().T_i_c.linear().transpose() * T_est.linear()).norm() * 180.0 / M_PI;
  r.extrinsic_translation_error_m = (T_est.translation() - sc.cam0().T_i_c.translation()).norm();
  r.extrinsic_sigma = sm.extrinsic_sigma();
  std::printf("final |dp| %.3f m (max %.3f), |dR| %.3f deg, |dv| %.3f m/s; dead reckoning %.2f m; frames <= %d, "
              "observed >= %d, marginalised %d, dropped %d, %.2f ms/update (%.1f iterations), bg (%.4f %.4f %.4f), ba (%.3f %.3f %.3f), "
              "position NEES %.2f, td %.2f ms (sigma %.2f, settled after %.2f s), extrinsic error %.3f deg %.4f m "
              "(sigma %.3f deg %.4f m)\n",
              r.final_position_error_m, r.max_position_error_m, r.final_rotation_error_deg, r.final_velocity_error_mps,
              r.dead_reckoning_error_m, r.max_frames, r.min_observed, r.marginalized, r.dropped, r.mean_solve_ms, r.mean_iterations,
              r.final_gyro_bias.x(), r.final_gyro_bias.y(), r.final_gyro_bias.z(), r.final_accel_bias.x(),
              r.final_accel_bias.y(), r.final_accel_bias.z(), r.nees_position, 1e3 * r.time_offset_s,
              1e3 * r.time_offset_sigma_s, r.time_offset_settled_s, r.extrinsic_rotation_error_deg,
              r.extrinsic_translation_error_m, r.extrinsic_sigma.head<3>().norm() * 180.0 / M_PI,
              r.extrinsic_sigma.tail<3>().norm());
  return r;
}

TEST(SlidingWindowSmoother, MonocularStaysOnTheTrajectory) {
  test::ScenarioOptions o;
  const RunResult r = run(o, 15.0);
  EXPECT_LT(r.final_position_error_m, 0.30);
  EXPECT_LT(r.final_rotation_error_deg, 1.0);
  EXPECT_LT(r.final_velocity_error_mps, 0.1);
  EXPECT_GT(r.dead_reckoning_error_m, 5.0 * r.final_position_error_m);  // vision is what keeps it there
  EXPECT_LE(r.max_frames, SmootherConfig{}.window_keyframes + 1);
  EXPECT_GT(r.marginalized, 10);
  EXPECT_GT(r.min_observed, 20);
  // Every update solved and ended converged or at the cap (the budget is lifted here, and none ends
  // without descent). Here 119 converged, 180 at the cap of 6.
  EXPECT_EQ(r.stops[static_cast<std::size_t>(SolveStop::kNone)] + r.stops[static_cast<std::size_t>(SolveStop::kNoDescent)] +
                r.stops[static_cast<std::size_t>(SolveStop::kTimeBudget)],
            0);
  EXPECT_GT(r.stops[static_cast<std::size_t>(SolveStop::kConverged)], 0);
  // The gyro bias is observable from vision + IMU within 15 s.
  EXPECT_LT((r.final_gyro_bias - o.gyro_bias).norm(), 1e-3);
}

TEST(SlidingWindowSmoother, StereoStaysOnTheTrajectory) {
  test::ScenarioOptions o;
  o.stereo = true;
  const RunResult r = run(o, 15.0);
  EXPECT_LT(r.final_position_error_m, 0.20);
  EXPECT_LT(r.final_rotation_error_deg, 1.0);
  EXPECT_LT(r.final_velocity_error_mps, 0.1);
  EXPECT_LT((r.final_gyro_bias - o.gyro_bias).norm(), 1e-3);
}

TEST(SlidingWindowSmoother, EstimatesTheCameraImuTimeOffsetOnline) {
  // Camera stamps 20 ms late (td = -20 ms; the calibration says 0). Without estimation the window
  // fits images to states 20 ms off; with it td converges and the error returns to that of a
  // recording without the offset. With no offset the estimate must stay at 0.
  test::ScenarioOptions o;
  o.camera_time_offset_s = -0.020;
  const RunResult fixed = run(o, 15.0);
  SmootherConfig online;
  online.estimate_time_offset = true;
  const RunResult est = run(o, 15.0, online);
  test::ScenarioOptions none;
  const RunResult clean = run(none, 15.0, online);
  const RunResult reference = run(none, 15.0);
  EXPECT_NEAR(est.time_offset_s, -0.020, 1e-3);
  EXPECT_GT(est.time_offset_settled_s, 0.0) << "td within 2 ms of the truth from some frame on";
  // Here 1.3 s; aarch64's arithmetic (fused multiply-adds) takes another path through the same
  // scenario: 8.65 s, ending at -20.75 ms (sigma 0.32).
  EXPECT_LT(est.time_offset_settled_s, 12.0);
  EXPECT_GT(est.time_offset_sigma_s, 0.0);
  EXPECT_LT(est.time_offset_sigma_s, 2e-3);
  EXPECT_LT(std::abs(est.time_offset_s - -0.020), 4.0 * est.time_offset_sigma_s + 2e-4) << "consistent sigma";
  EXPECT_NEAR(clean.time_offset_s, 0.0, 1e-3);
  EXPECT_EQ(fixed.time_offset_s, 0.0) << "not estimated: the calibration's";
  EXPECT_LT(est.max_position_error_m, fixed.max_position_error_m);
  EXPECT_LT(est.max_position_error_m, 1.5 * reference.max_position_error_m + 0.02);
  EXPECT_LT(clean.max_position_error_m, 1.5 * reference.max_position_error_m + 0.02);
}

TEST(SlidingWindowSmoother, TimeOffsetStaysWithinItsHardBound) {
  // The true td (-20 ms) lies outside a 5 ms bound: td runs to the bound's edge and stays there,
  // never beyond, and the window keeps tracking on the best td it may take. With the default
  // bound (50 ms) the same run is never clamped.
  test::ScenarioOptions o;
  o.camera_time_offset_s = -0.020;
  SmootherConfig bounded;
  bounded.estimate_time_offset = true;
  bounded.time_offset_bound_s = 0.005;
  const RunResult b = run(o, 6.0, bounded);
  EXPECT_GT(b.time_offset_clamps, 0U);
  EXPECT_LE(b.max_abs_time_offset_s, 0.005 + 1e-12);
  EXPECT_NEAR(b.time_offset_s, -0.005, 1e-6) << "at the edge nearest the truth";
  EXPECT_LT(b.max_position_error_m, 0.5);
  SmootherConfig open;
  open.estimate_time_offset = true;
  const RunResult u = run(o, 6.0, open);
  EXPECT_EQ(u.time_offset_clamps, 0U);
  EXPECT_LT(u.time_offset_s, -0.010) << "unbounded it goes on towards -20 ms";
}

TEST(SlidingWindowSmoother, RefinesTheCameraImuExtrinsicOnline) {
  // cam0's T_i_c given 5 deg off about an oblique axis and 3 cm off. Without refinement the window
  // carries the error; with it the extrinsic converges to the truth and the trajectory error to
  // that of the right calibration. With the right calibration the estimate must stay there.
  test::ScenarioOptions o;
  ExtrinsicError err;
  err.R_err = Eigen::AngleAxisd(5.0 * M_PI / 180.0, Eigen::Vector3d(0.3, 1.0, 0.2).normalized()).toRotationMatrix();
  err.dt_err_m = Eigen::Vector3d(0.02, -0.015, 0.015);
  SmootherConfig online;
  online.estimate_extrinsics = true;
  const RunResult fixed = run(o, 15.0, {}, err);
  const RunResult est = run(o, 15.0, online, err);
  const RunResult clean = run(o, 15.0, online);
  const RunResult reference = run(o, 15.0);
  EXPECT_NEAR(fixed.extrinsic_rotation_error_deg, 5.0, 1e-9) << "not estimated: the given one";
  EXPECT_LT(est.extrinsic_rotation_error_deg, 0.5);
  EXPECT_LT(est.extrinsic_translation_error_m, 0.015);
  EXPECT_LT(clean.extrinsic_rotation_error_deg, 0.5);
  EXPECT_LT(clean.extrinsic_translation_error_m, 0.015);
  EXPECT_GT(est.extrinsic_sigma.minCoeff(), 0.0);
  EXPECT_LT(est.extrinsic_sigma.head<3>().maxCoeff(), 0.05) << "the rotation is observed, not held by the prior";
  EXPECT_EQ(fixed.extrinsic_sigma.maxCoeff(), 0.0);
  EXPECT_LT(est.final_rotation_error_deg, fixed.final_rotation_error_deg);
  EXPECT_LT(est.max_position_error_m, 1.5 * reference.max_position_error_m + 0.02);
  EXPECT_LT(clean.max_position_error_m, 1.5 * reference.max_position_error_m + 0.02);
}

TEST(SlidingWindowSmoother, RefinesTheExtrinsicAndTheTimeOffsetTogetherInStereo) {
  // All seven globals at once (td first, then the extrinsic), and the stereo rig moving with cam0.
  test::ScenarioOptions o;
  o.stereo = true;
  o.camera_time_offset_s = -0.010;
  ExtrinsicError err;
  err.R_err = Eigen::AngleAxisd(5.0 * M_PI / 180.0, Eigen::Vector3d(1.0, -0.4, 0.3).normalized()).toRotationMatrix();
  err.dt_err_m = Eigen::Vector3d(-0.02, 0.01, 0.02);
  SmootherConfig online;
  online.estimate_extrinsics = true;
  online.estimate_time_offset = true;
  const RunResult est = run(o, 15.0, online, err);
  test::ScenarioOptions none;
  none.stereo = true;
  const RunResult reference = run(none, 15.0);
  EXPECT_NEAR(est.time_offset_s, -0.010, 1e-3);
  EXPECT_LT(est.extrinsic_rotation_error_deg, 0.5);
  EXPECT_LT(est.extrinsic_translation_error_m, 0.015);
  EXPECT_LT(est.max_position_error_m, 1.5 * reference.max_position_error_m + 0.05);
}

TEST(SlidingWindowSmoother, TimeBudgetBoundsTheIterations) {
  // A budget of zero leaves the one iteration every update makes; the window keeps working.
  test::Scenario sc;
  SmootherConfig c;
  c.time_budget_ms = 0.0;
  SlidingWindowSmoother sm(c, sc.noise(), sc.cam0());
  int updates = 0, max_iterations = 0, budget_stops = 0;
  for (int64_t t = 900'000'000; t <= 3'000'000'000; t += 5'000'000) {
    sm.add_imu(sc.imu(t));
    if (t == 1'000'000'000) sm.initialize(sc.truth(t), test::scenario_initial_covariance());
    if (t > 1'000'000'000 && t % 50'000'000 == 0) {
      const SmootherUpdate u = sm.add_frame(sc.frame(t));
      max_iterations = std::max(max_iterations, u.iterations);
      budget_stops += u.stop == SolveStop::kTimeBudget ? 1 : 0;
      ++updates;
    }
  }
  EXPECT_EQ(updates, 40);
  EXPECT_EQ(max_iterations, 1);
  EXPECT_GT(budget_stops, 30) << "reported as stopped by the budget (not converged in one iteration)";
  EXPECT_LT((sm.newest().nav.p_w - sc.truth(sm.newest().nav.t_ns).nav.p_w).norm(), 0.3);
}

TEST(SlidingWindowSmoother, RefusesFramesItCannotUse) {
  test::Scenario sc;
  SlidingWindowSmoother sm(SmootherConfig{}, sc.noise(), sc.cam0());
  TrackedFrame f = sc.frame(1'000'000'000);
  EXPECT_EQ(sm.add_frame(f).rejection, FrameRejection::kNotInitialized);
  for (int64_t t = 0; t <= 1'000'000'000; t += 5'000'000) sm.add_imu(sc.imu(t));
  ASSERT_TRUE(sm.initialize(sc.truth(1'000'000'000), test::scenario_initial_covariance()));
  EXPECT_EQ(sm.add_frame(f).rejection, FrameRejection::kTimeNotIncreasing);
  f.t_ns = 1'100'000'000;  // beyond the IMU
  EXPECT_EQ(sm.add_frame(f).rejection, FrameRejection::kImuNotCovering);
  EXPECT_EQ(sm.frames(), 1);
  // Covered, but across a 150 ms hole (longer than max_imu_gap_s = 0.1): not bridged.
  sm.add_imu(sc.imu(1'150'000'000));
  for (int64_t t = 1'155'000'000; t <= 1'300'000'000; t += 5'000'000) sm.add_imu(sc.imu(t));
  f = sc.frame(1'200'000'000);
  EXPECT_EQ(sm.add_frame(f).rejection, FrameRejection::kImuGap);
  EXPECT_EQ(sm.frames(), 1);
  // With max_imu_gap_s = 0.2 the same hole is bridged.
  SmootherConfig wide;
  wide.max_imu_gap_s = 0.2;
  SlidingWindowSmoother sw(wide, sc.noise(), sc.cam0());
  for (int64_t t = 0; t <= 1'000'000'000; t += 5'000'000) sw.add_imu(sc.imu(t));
  ASSERT_TRUE(sw.initialize(sc.truth(1'000'000'000), test::scenario_initial_covariance()));
  for (int64_t t = 1'150'000'000; t <= 1'300'000'000; t += 5'000'000) sw.add_imu(sc.imu(t));
  EXPECT_EQ(sw.add_frame(f).rejection, FrameRejection::kNone) << "max_imu_gap_s = 0.2 bridges 150 ms";
  EXPECT_EQ(sw.frames(), 2);
}

TEST(SlidingWindowSmoother, RejectsAnUnusableConfiguration) {
  test::Scenario sc;
  SmootherConfig c;
  c.window_keyframes = kMaxWindowFrames;
  EXPECT_THROW(SlidingWindowSmoother(c, sc.noise(), sc.cam0()), std::invalid_argument);
  c = SmootherConfig{};
  c.reprojection_sigma_px = 0.0;
  EXPECT_THROW(SlidingWindowSmoother(c, sc.noise(), sc.cam0()), std::invalid_argument);
  c = SmootherConfig{};
  c.max_imu_gap_s = 0.0;
  EXPECT_THROW(SlidingWindowSmoother(c, sc.noise(), sc.cam0()), std::invalid_argument);
  c = SmootherConfig{};
  c.estimate_time_offset = true;
  EXPECT_NO_THROW(SlidingWindowSmoother(c, sc.noise(), sc.cam0()));
  c.time_offset_sigma_s = 0.0;
  EXPECT_THROW(SlidingWindowSmoother(c, sc.noise(), sc.cam0()), std::invalid_argument);
  c = SmootherConfig{};
  c.estimate_extrinsics = true;
  EXPECT_NO_THROW(SlidingWindowSmoother(c, sc.noise(), sc.cam0()));
  c.extrinsic_translation_sigma_m = 0.0;
  EXPECT_THROW(SlidingWindowSmoother(c, sc.noise(), sc.cam0()), std::invalid_argument);
}

}  // namespace
}  // namespace vio::core
