// The dynamic (moving-start) initialisation, unit by unit and together, on the synthetic circling
// scenario of estimator_scenario.hpp: the rotation-aided SfM recovers the camera centres up to
// scale, the linear alignment recovers scale, gravity and velocities, and the initializer's state
// starts the smoother, which then tracks; degenerate inputs (no translation, no acceleration) are
// refused, not solved; add_frame() allocates nothing.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "estimator_scenario.hpp"
#include "vio/core/estimator/imu_sample_buffer.hpp"
#include "vio/core/estimator/rotation_aided_sfm.hpp"
#include "vio/core/estimator/sliding_window_smoother.hpp"
#include "vio/core/estimator/visual_inertial_alignment.hpp"
#include "vio/core/estimator/visual_inertial_initializer.hpp"
#include "vio/core/imu/imu_preintegrator.hpp"
#include "vio/core/imu/tilt.hpp"
#include "vio/rt/alloc_guard.hpp"

namespace vio::core {
namespace {

constexpr int64_t kFrameNs = 50'000'000;  // 20 Hz
constexpr int64_t kImuNs = 5'000'000;     // 200 Hz
constexpr int64_t kStartNs = 2'000'000'000;

Eigen::Isometry3d T_w_c(const test::Scenario& sc, int64_t t_ns) {
  const WindowState x = sc.truth(t_ns);
  Eigen::Isometry3d T_w_i = Eigen::Isometry3d::Identity();
  T_w_i.linear() = x.nav.R_w_i;
  T_w_i.translation() = x.nav.p_w;
  return T_w_i * sc.cam0().T_i_c;
}

std::vector<SfmObservation> observations(const TrackedFrame& f) {
  std::vector<SfmObservation> o;
  for (const TrackedFeature& t : f.features) o.push_back({t.id, t.xy});
  return o;
}

// Frames k = 0..K-1 at kStartNs + k kFrameNs into the SfM with the true camera rotations; returns
// the true camera centres in c0.
std::vector<Eigen::Vector3d> fill_sfm(test::Scenario& sc, RotationAidedSfm& sfm, int K, double outlier_share = 0.0) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const Eigen::Isometry3d T_c0_w = T_w_c(sc, kStartNs).inverse();
  std::vector<Eigen::Vector3d> truth;
  for (int k = 0; k < K; ++k) {
    const int64_t t = kStartNs + k * kFrameNs;
    const Eigen::Isometry3d T_c0_ck = T_c0_w * T_w_c(sc, t);
    std::vector<SfmObservation> o = observations(sc.frame(t));
    for (SfmObservation& ob : o) {
      if (k > 0 && u(rng) < outlier_share) ob.xy += Eigen::Vector2d(0.05, -0.03);  // a ~20 px mismatch
    }
    sfm.add_frame(T_c0_ck.linear(), o);
    truth.push_back(T_c0_ck.translation());
  }
  return truth;
}

double worst_relative_position_error(const RotationAidedSfm& sfm, const SfmSolution& s,
                                     const std::vector<Eigen::Vector3d>& truth) {
  const double scale = truth[static_cast<std::size_t>(s.reference_frame)].norm();
  double worst = 0.0;
  for (int k = 0; k < sfm.frames(); ++k) {
    worst = std::max(worst, (sfm.position(k) * scale - truth[static_cast<std::size_t>(k)]).norm() / scale);
  }
  return worst;
}

TEST(RotationAidedSfm, ExactBearingsGiveTheCameraCentresUpToScale) {
  test::ScenarioOptions o;
  o.pixel_sigma = 0.0;
  test::Scenario sc(o);
  RotationAidedSfm sfm(RotationAidedSfmConfig{});
  const auto truth = fill_sfm(sc, sfm, 10);
  const SfmSolution s = sfm.solve();
  ASSERT_TRUE(s.ok) << to_string(s.failure);
  EXPECT_EQ(s.reference_frame, 9);
  EXPECT_NEAR(sfm.position(s.reference_frame).norm(), 1.0, 1e-12);
  EXPECT_GT(s.landmarks, 50);
  EXPECT_LT(s.rms_rad, 1e-9);
  EXPECT_LT(worst_relative_position_error(sfm, s, truth), 1e-7);
}

TEST(RotationAidedSfm, PixelNoiseAndTenPercentOutliers) {
  test::Scenario sc;  // 0.5 px noise
  RotationAidedSfm sfm(RotationAidedSfmConfig{});
  const auto truth = fill_sfm(sc, sfm, 10, 0.1);
  const SfmSolution s = sfm.solve();
  ASSERT_TRUE(s.ok) << to_string(s.failure);
  EXPECT_LT(s.rms_rad, 3e-3);
  EXPECT_LT(worst_relative_position_error(sfm, s, truth), 0.05);
}

TEST(RotationAidedSfm, DropOldestKeepsTheGeometry) {
  test::ScenarioOptions o;
  o.pixel_sigma = 0.0;
  test::Scenario sc(o);
  RotationAidedSfm sfm(RotationAidedSfmConfig{});
  auto truth = fill_sfm(sc, sfm, 11);
  sfm.drop_oldest();
  // The truth w.r.t. the new first camera.
  const Eigen::Isometry3d T_c1_w = T_w_c(sc, kStartNs + kFrameNs).inverse();
  for (int k = 0; k < 10; ++k) truth[static_cast<std::size_t>(k)] = (T_c1_w * T_w_c(sc, kStartNs + (k + 1) * kFrameNs)).translation();
  truth.pop_back();
  const SfmSolution s = sfm.solve();
  ASSERT_TRUE(s.ok) << to_string(s.failure);
  EXPECT_LT(worst_relative_position_error(sfm, s, truth), 1e-7);
}

// The gyro's rotations drifting as a bias does (0.05 rad/s about an oblique axis in the camera
// frame, 4.6 deg over the 1.6 s of 9 frames 0.2 s apart, the initializer's window), with the bias
// Jacobian of that drift (R_k Exp(t_k db)). As the initializer does, the rotations are integrated
// again about each estimate and the change measured about them (3 passes): refine_gyro_bias() finds
// the drift from the images and turns the cameras back onto the truth. One pass from the full drift
// is not enough: it lands 0.008 rad/s off here and 0.035 rad/s off on aarch64's arithmetic (the same
// data), the images resolving the bias well only near it.
TEST(RotationAidedSfm, BiasRefinementMeasuresTheGyrosDriftFromTheImages) {
  const Eigen::Vector3d drift_rps = Eigen::Vector3d(0.6, -0.3, 0.75).normalized() * 0.05;
  test::Scenario sc;  // 0.5 px noise
  RotationAidedSfm sfm(RotationAidedSfmConfig{});
  const Eigen::Isometry3d T_c0_w = T_w_c(sc, kStartNs).inverse();
  std::vector<Eigen::Matrix3d> R_true;
  std::vector<double> t_s;
  constexpr int64_t kSpacingNs = 200'000'000;
  for (int k = 0; k < 9; ++k) {
    const int64_t t = kStartNs + k * kSpacingNs;
    const Eigen::Isometry3d T_c0_ck = T_c0_w * T_w_c(sc, t);
    R_true.push_back(T_c0_ck.linear());
    t_s.push_back(static_cast<double>(k * kSpacingNs) * 1e-9);
    sfm.add_frame(T_c0_ck.linear(), observations(sc.frame(t)));
  }
  const auto worst_rotation_error = [&]() {
    double worst = 0.0;
    for (int k = 0; k < sfm.frames(); ++k) {
      worst = std::max(worst, so3_log(R_true[static_cast<std::size_t>(k)].transpose() * sfm.rotation(k)).norm());
    }
    return worst;
  };
  Eigen::Vector3d estimate = Eigen::Vector3d::Zero();  // of the drift's correction, -drift_rps
  double drift_rad = 0.0;
  for (int pass = 0; pass < 3; ++pass) {
    for (int k = 0; k < 9; ++k) {
      const auto i = static_cast<std::size_t>(k);
      sfm.set_given_rotation(k, R_true[i] * so3_exp(drift_rps * t_s[i]) * so3_exp(estimate * t_s[i]), t_s[i] * Eigen::Matrix3d::Identity());
    }
    const SfmSolution s = sfm.solve();
    ASSERT_TRUE(s.ok) << to_string(s.failure);
    if (pass == 0) drift_rad = worst_rotation_error();
    const SfmBiasRefinement r = sfm.refine_gyro_bias();
    ASSERT_TRUE(r.ok);
    estimate += r.bias_change;
    std::printf("pass %d: drift left %.4f rad/s, worst rotation error %.3f deg, rms %.2f -> %.2f mrad, %d iterations\n", pass,
                (estimate + drift_rps).norm(), worst_rotation_error() * 180.0 / M_PI, r.rms_before_rad * 1e3, r.rms_rad * 1e3, r.iterations);
    EXPECT_LT(r.rms_rad, r.rms_before_rad + 1e-6);
  }
  EXPECT_GT(drift_rad, 4.0 * M_PI / 180.0);
  EXPECT_LT((estimate + drift_rps).norm(), 0.01);  // the correction undoes the drift
  EXPECT_LT(worst_rotation_error(), 1.0 * M_PI / 180.0);
}

TEST(RotationAidedSfm, PureRotationIsRefusedForParallax) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-3.0, 3.0), z(4.0, 10.0);
  std::vector<Eigen::Vector3d> points;
  for (int j = 0; j < 200; ++j) points.emplace_back(u(rng), u(rng), z(rng));
  RotationAidedSfm sfm(RotationAidedSfmConfig{});
  for (int k = 0; k < 10; ++k) {
    const Eigen::Matrix3d R_c0_ck = Eigen::AngleAxisd(0.01 * k, Eigen::Vector3d::UnitY()).toRotationMatrix();
    std::vector<SfmObservation> o;
    for (int j = 0; j < 200; ++j) {
      const Eigen::Vector3d p = R_c0_ck.transpose() * points[static_cast<std::size_t>(j)];
      o.push_back({static_cast<uint64_t>(j + 1), p.head<2>() / p.z()});
    }
    sfm.add_frame(R_c0_ck, o);
  }
  const SfmSolution s = sfm.solve();
  EXPECT_FALSE(s.ok);
  EXPECT_EQ(s.failure, SfmFailure::kInsufficientParallax);
  EXPECT_LT(s.median_parallax_rad, 1e-9);
}

// Alignment inputs from the scenario's truth: camera centres divided by `scale`, true rotations,
// the IMU preintegrated between the frames about the true bias (or about zero).
struct AlignmentInputs {
  std::vector<AlignmentFrame> frames;
  std::vector<AlignmentInterval> intervals;
  Eigen::Matrix3d R_c0_w;
};

AlignmentInputs alignment_inputs(test::Scenario& sc, int K, double scale, bool true_bias = true) {
  AlignmentInputs in;
  const Eigen::Isometry3d T_c0_w = T_w_c(sc, kStartNs).inverse();
  in.R_c0_w = T_c0_w.linear();
  ImuSampleBuffer buffer(4000);
  for (int64_t t = kStartNs - 100 * kImuNs; t <= kStartNs + K * kFrameNs + 10 * kImuNs; t += kImuNs) buffer.push(sc.imu(t));
  ImuPreintegrator pre(sc.noise());
  ImuBias bias;
  if (true_bias) {
    bias.gyro_rps = sc.options().gyro_bias;
    bias.accel_mps2 = sc.options().accel_bias;
  }
  for (int k = 0; k < K; ++k) {
    const int64_t t = kStartNs + k * kFrameNs;
    AlignmentFrame f;
    f.R_c0_b = in.R_c0_w * sc.truth(t).nav.R_w_i;
    f.p_c0_c = (T_c0_w * T_w_c(sc, t)).translation() / scale;
    in.frames.push_back(f);
    if (k + 1 < K) {
      EXPECT_TRUE(buffer.preintegrate(t, t + kFrameNs, bias, pre));
      in.intervals.push_back({pre.dt_s(), pre.delta_p(), pre.delta_v()});
    }
  }
  return in;
}

TEST(VisualInertialAlignment, RecoversScaleGravityAndVelocities) {
  test::ScenarioOptions o;
  o.imu_noise = false;
  test::Scenario sc(o);
  const int K = 12;
  const AlignmentInputs in = alignment_inputs(sc, K, 2.5);
  const VisualInertialAlignmentResult r = align_visual_inertial(in.frames, in.intervals, sc.cam0().T_i_c.translation());
  ASSERT_TRUE(r.ok) << to_string(r.failure);
  EXPECT_NEAR(r.scale, 2.5, 2.5 * 2e-3);
  const Eigen::Vector3d g_true = in.R_c0_w * standard_gravity_w();
  EXPECT_NEAR(r.g_c0.norm(), standard_gravity_w().norm(), 1e-9);
  EXPECT_LT(std::acos(std::min(1.0, r.g_c0.normalized().dot(g_true.normalized()))), 0.2 * M_PI / 180.0);
  EXPECT_NEAR(r.unrefined_gravity_mps2, 9.81, 0.2);
  for (int k = 0; k < K; ++k) {
    const Eigen::Vector3d v_true = in.R_c0_w * sc.truth(kStartNs + k * kFrameNs).nav.v_w;
    EXPECT_LT((r.v_c0[k] - v_true).norm(), 0.02) << "frame " << k;
  }
}

// The known limit of neglecting the accelerometer bias (as VINS-Mono's alignment does) on a smooth
// start: the scenario's 0.07 m/s^2 bias, left in the preintegration, moves the scale of this
// 0.55 s window by more than 20 % (measured 1.68 for 2.5), while IMU white noise alone moves it by
// a few percent (2.41). The moving start must therefore not trust the scale of such a window.
TEST(VisualInertialAlignment, NeglectedAccelerometerBiasMovesTheScaleOfASmoothStart) {
  test::Scenario noisy;
  const AlignmentInputs with_bias = alignment_inputs(noisy, 12, 2.5, true);
  const VisualInertialAlignmentResult a = align_visual_inertial(with_bias.frames, with_bias.intervals,
                                                                noisy.cam0().T_i_c.translation());
  ASSERT_TRUE(a.ok) << to_string(a.failure);
  EXPECT_NEAR(a.scale, 2.5, 0.25);
  test::Scenario noisy_again;  // the same seed: the same IMU noise
  const AlignmentInputs without = alignment_inputs(noisy_again, 12, 2.5, false);
  const VisualInertialAlignmentResult b = align_visual_inertial(without.frames, without.intervals,
                                                                noisy_again.cam0().T_i_c.translation());
  ASSERT_TRUE(b.ok) << to_string(b.failure);
  EXPECT_LT(b.scale, 0.8 * 2.5);
}

TEST(VisualInertialAlignment, WithoutAccelerationScaleIsNotObservable) {
  // A straight line at constant speed, no rotation: s dP = v dt for any s.
  std::vector<AlignmentFrame> frames(10);
  std::vector<AlignmentInterval> intervals(9);
  const Eigen::Vector3d v(1.0, 0.2, 0.0), g = standard_gravity_w();
  for (int k = 0; k < 10; ++k) frames[static_cast<std::size_t>(k)].p_c0_c = v * (0.05 * k) / 3.0;
  for (auto& m : intervals) {
    m.dt_s = 0.05;
    m.alpha = -0.5 * g * 0.05 * 0.05;  // the specific force of standing still in gravity
    m.beta = -g * 0.05;
  }
  const VisualInertialAlignmentResult r = align_visual_inertial(frames, intervals, Eigen::Vector3d::Zero());
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.failure, AlignmentFailure::kSingular);
}

TEST(VisualInertialAlignment, WrongSizesAreRefused) {
  std::vector<AlignmentFrame> frames(2);
  std::vector<AlignmentInterval> intervals(1);
  EXPECT_EQ(align_visual_inertial(frames, intervals, Eigen::Vector3d::Zero()).failure, AlignmentFailure::kTooFewFrames);
}

// The whole moving start: initializer -> smoother on the noisy scenario (IMU noise and biases,
// 0.5 px), frames from t = 2 s on, for several seeds. Then the smoother runs from the
// initializer's state for the rest of the 9 s.
struct MovingStart {
  Eigen::Vector3d gyro_bias_rps{0.002, -0.003, 0.001};  // the scenario's default
  bool estimate_gyro_bias = true;
  // Results.
  Eigen::Vector3d estimated_gyro_bias_rps = Eigen::Vector3d::Zero();
  double significance = 0.0;
  double tilt_error_rad = 0.0;
  double body_velocity_error_mps = 0.0;
  double worst_position_error_m = 0.0;
};

void moving_start(unsigned seed, MovingStart& ms) {
  test::ScenarioOptions so;
  so.seed = seed;
  so.gyro_bias = ms.gyro_bias_rps;
  test::Scenario sc(so);
  VisualInertialInitializerConfig ic;
  ic.estimate_gyro_bias = ms.estimate_gyro_bias;
  VisualInertialInitializer init(ic, sc.noise(), sc.cam0());
  SmootherConfig smc;
  smc.time_budget_ms = 1e9;  // deterministic iterations whatever the build's speed (TSan: 10x slower)
  SlidingWindowSmoother sm(smc, sc.noise(), sc.cam0());
  ImuSampleBuffer buffer(4000);
  bool initialised = false;
  std::size_t allocations = 0;
  int64_t t_init = 0;
  double worst_position_error = 0.0;
  Eigen::Vector3d p0_true = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R_w0_w = Eigen::Matrix3d::Identity();  // truth world -> estimator world
  const int64_t t_end = kStartNs + 9'000'000'000;
  for (int64_t t = kStartNs - 200 * kImuNs; t <= t_end; t += kImuNs) {
    const ImuMeasurement m = sc.imu(t);
    buffer.push(m);
    sm.add_imu(m);
    if (t < kStartNs || (t - kStartNs) % kFrameNs != 0) continue;
    const TrackedFrame f = sc.frame(t);
    if (!initialised) {
      rt::AllocGuard g;
      const ViInitStatus st = init.add_frame(f, t, buffer);
      allocations += g.allocations();
      if (st != ViInitStatus::kInitialized) continue;
      initialised = true;
      t_init = t;
      const VisualInertialInitialization& r = init.result();
      const WindowState truth = sc.truth(t);
      EXPECT_EQ(r.state.nav.t_ns, t);
      ms.estimated_gyro_bias_rps = r.state.bias.gyro_rps;
      ms.significance = init.last_gyro_bias_significance();
      ms.tilt_error_rad = tilt_angle_between(r.state.nav.R_w_i, truth.nav.R_w_i);
      ms.body_velocity_error_mps =
          (r.state.nav.R_w_i.transpose() * r.state.nav.v_w - truth.nav.R_w_i.transpose() * truth.nav.v_w).norm();
      ASSERT_TRUE(sm.initialize(r.state, r.covariance));
      p0_true = truth.nav.p_w;
      R_w0_w = r.state.nav.R_w_i * truth.nav.R_w_i.transpose();
      continue;
    }
    const SmootherUpdate u = sm.add_frame(f);
    ASSERT_EQ(u.rejection, FrameRejection::kNone);
    // Position in the estimator's world (origin and yaw of the start).
    const Eigen::Vector3d p_true = R_w0_w * (sc.truth(t).nav.p_w - p0_true);
    worst_position_error = std::max(worst_position_error, (sm.newest().nav.p_w - p_true).norm());
  }
  ASSERT_TRUE(initialised) << "last SfM: " << to_string(init.last_sfm().failure)
                           << ", last alignment: " << to_string(init.last_alignment().failure);
  // The first attempt (1.5 s window, a frame each 0.2 s) succeeds.
  EXPECT_EQ(init.result().attempts, 1);
  EXPECT_EQ(init.result().frames, 9);
  EXPECT_NEAR(init.result().window_s, 1.6, 1e-9);
  EXPECT_EQ(t_init - kStartNs, 1'600'000'000);
  EXPECT_EQ(allocations, 0U);
  ms.worst_position_error_m = worst_position_error;
}

TEST(VisualInertialInitializer, MovingStartInitialisesAndTheSmootherTracks) {
  for (unsigned seed : {1U, 4U, 7U}) {
    SCOPED_TRACE(seed);
    MovingStart ms;
    moving_start(seed, ms);
    // The scenario's 0.004 rad/s bias is below what the window resolves (significance 6-8, under
    // min_gyro_bias_significance): the start keeps a zero bias.
    EXPECT_TRUE(ms.estimated_gyro_bias_rps.isZero());
    EXPECT_GT(ms.significance, 0.0);
    EXPECT_LT(ms.tilt_error_rad, 1.0 * M_PI / 180.0);
    // Velocity in the body frame (yaw-free): within 0.15 m/s of the truth's 1.2 m/s.
    EXPECT_LT(ms.body_velocity_error_mps, 0.15);
    // 8.8 m travelled in the 7.4 s after the start.
    EXPECT_LT(ms.worst_position_error_m, 0.25);
  }
}

// A gyro bias of EuRoC's size (V1_01's is about 0.08 rad/s about z): 8 deg of rotation over the
// 1.6 s window if left in. The initializer measures it against the images, so the start is as good
// as with the small bias above. Without the estimate (the smoother starting from a zero bias) the
// same run ends 0.8-1.2 m off, with the tilt 3-3.7 deg and the velocity 0.55-0.7 m/s wrong (8 seeds).
TEST(VisualInertialInitializer, MovingStartEstimatesALargeGyroBias) {
  const Eigen::Vector3d bg(-0.02, 0.03, 0.08);
  {
    MovingStart ms;
    ms.gyro_bias_rps = bg;
    ms.estimate_gyro_bias = false;
    moving_start(1U, ms);
    EXPECT_GT(ms.worst_position_error_m, 0.5);
    EXPECT_GT(ms.tilt_error_rad, 2.0 * M_PI / 180.0);
  }
  for (unsigned seed : {1U, 4U}) {
    SCOPED_TRACE(seed);
    MovingStart ms;
    ms.gyro_bias_rps = bg;
    moving_start(seed, ms);
    std::printf("seed %u: significance %.1f, gyro bias error %.4f rad/s (of %.3f), tilt %.3f deg, body velocity %.3f m/s, worst position %.3f m\n",
                seed, ms.significance, (ms.estimated_gyro_bias_rps - bg).norm(), bg.norm(), ms.tilt_error_rad * 180.0 / M_PI,
                ms.body_velocity_error_mps, ms.worst_position_error_m);
    // Over 8 seeds: bias 0.0011-0.0052 rad/s off, tilt 0.26-0.66 deg, velocity 0.03-0.2 m/s, worst
    // position 0.05-0.42 m (the same as the zero start reaches with the small bias on these seeds).
    EXPECT_LT((ms.estimated_gyro_bias_rps - bg).norm(), 0.006);
    EXPECT_LT(ms.tilt_error_rad, 1.0 * M_PI / 180.0);
    EXPECT_LT(ms.body_velocity_error_mps, 0.25);
    EXPECT_LT(ms.worst_position_error_m, 0.45);
  }
}

TEST(VisualInertialInitializer, BadConfigurationIsRefused) {
  test::Scenario sc;
  VisualInertialInitializerConfig c;
  c.min_frames = 2;
  EXPECT_THROW(VisualInertialInitializer(c, sc.noise(), sc.cam0()), std::invalid_argument);
  c = {};
  c.sfm.max_frames = kAlignmentMaxFrames + 1;
  EXPECT_THROW(VisualInertialInitializer(c, sc.noise(), sc.cam0()), std::invalid_argument);
}

}  // namespace
}  // namespace vio::core
