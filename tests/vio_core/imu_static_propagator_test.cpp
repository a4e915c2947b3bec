// StaticInitializer and ImuPropagator on synthetic data.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include <Eigen/Eigenvalues>

#include "euroc_imu_noise.hpp"
#include "vio/core/imu/imu_preintegrator.hpp"
#include "vio/core/imu/imu_propagator.hpp"
#include "vio/core/imu/so3.hpp"
#include "vio/core/imu/static_initializer.hpp"
#include "vio/core/imu/tilt.hpp"

namespace vio::core {
namespace {

// A body at rest with orientation R_w_i: gyro = bias + noise, accel = R^T (-g_w) + bias + noise.
ImuMeasurement still_sample(int64_t t_ns, const Eigen::Matrix3d& R_w_i, const ImuBias& b,
                            std::mt19937& rng, double vibration_mps2) {
  std::normal_distribution<double> n(0.0, 1.0);
  ImuMeasurement m;
  m.t_ns = t_ns;
  m.gyro_rps = b.gyro_rps + 2.4e-3 * Eigen::Vector3d(n(rng), n(rng), n(rng));
  m.accel_mps2 = R_w_i.transpose() * Eigen::Vector3d(0, 0, kStandardGravityMps2) + b.accel_mps2 +
                 vibration_mps2 * Eigen::Vector3d(n(rng), n(rng), n(rng));
  return m;
}

TEST(StaticInitializer, InitialisesAfterOneSecondOfStillness) {
  std::mt19937 rng(1);
  const Eigen::Matrix3d R = so3_exp(Eigen::Vector3d(0.3, -0.2, 1.4));  // yaw 1.4 rad: lost, by design
  ImuBias b;
  b.gyro_rps = {0.01, -0.03, 0.08};
  StaticInitializer init(StaticInitializerConfig{}, test::euroc_imu_noise());
  StaticInitStatus st = StaticInitStatus::kCollecting;
  int64_t t = 5'000'000'000;
  while (st != StaticInitStatus::kInitialized && t < 10'000'000'000) {
    st = init.add(still_sample(t, R, b, rng, 0.05));
    t += 5'000'000;
  }
  ASSERT_TRUE(init.initialized());
  const StaticInitialization& r = init.result();
  EXPECT_EQ(r.time_to_initialize_ns, 1'000'000'000);
  EXPECT_EQ(r.window.samples, 201U);
  EXPECT_LT(tilt_angle_between(r.state.R_w_i, R), 1e-3);  // 0.05 m/s^2 / g / sqrt(200) ~ 4e-4
  EXPECT_NEAR(roll_pitch_of(r.state.R_w_i).roll_rad, roll_pitch_of(R).roll_rad, 1e-3);
  EXPECT_NEAR(roll_pitch_of(r.state.R_w_i).pitch_rad, roll_pitch_of(R).pitch_rad, 1e-3);
  EXPECT_LT((r.bias.gyro_rps - b.gyro_rps).norm(), 1e-3);
  EXPECT_EQ(r.bias.accel_mps2, Eigen::Vector3d::Zero());
  EXPECT_EQ(r.state.v_w, Eigen::Vector3d::Zero());
  // Yaw of the estimate is 0 by convention.
  const Eigen::Vector3d x_w = r.state.R_w_i.col(0);
  EXPECT_NEAR(std::atan2(x_w.y(), x_w.x()), 0.0, 1e-12);
  // The covariance is symmetric positive definite; yaw has the prior sigma, tilt is tight.
  const Matrix15d& P = r.covariance;
  EXPECT_LT((P - P.transpose()).norm(), 1e-15);
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Matrix15d>(P).eigenvalues().minCoeff(), 0.0);
  const Eigen::Vector3d u = r.state.R_w_i.row(2).transpose();
  EXPECT_NEAR(std::sqrt(u.dot(P.block<3, 3>(kRot, kRot) * u)), 3.14159, 1e-3);
  const Eigen::Vector3d horizontal = u.unitOrthogonal();
  EXPECT_NEAR(std::sqrt(horizontal.dot(P.block<3, 3>(kRot, kRot) * horizontal)), 0.1 / 9.81, 1e-3);
  EXPECT_EQ(init.add(still_sample(t, R, b, rng, 0.05)), StaticInitStatus::kInitialized);
}

// A slow constant rotation, a vibrating body and a dropout must not initialise.
TEST(StaticInitializer, RejectsMotionVibrationAndGaps) {
  std::mt19937 rng(2);
  ImuBias b;
  {
    StaticInitializer init(StaticInitializerConfig{}, test::euroc_imu_noise());
    for (int64_t t = 0; t < 3'000'000'000; t += 5'000'000) {
      ImuMeasurement m = still_sample(t, Eigen::Matrix3d::Identity(), b, rng, 0.05);
      m.gyro_rps += Eigen::Vector3d(0.0, 0.0, 0.3);  // 17 deg/s turn
      init.add(m);
    }
    EXPECT_FALSE(init.initialized());
    EXPECT_NEAR(init.last_window().gyro_mean_rps.norm(), 0.3, 0.01);
  }
  {
    StaticInitializer init(StaticInitializerConfig{}, test::euroc_imu_noise());
    for (int64_t t = 0; t < 3'000'000'000; t += 5'000'000) {
      init.add(still_sample(t, Eigen::Matrix3d::Identity(), b, rng, 0.6));
    }
    EXPECT_FALSE(init.initialized());
    EXPECT_GT(init.last_window().accel_norm_std_mps2, 0.3);
  }
  {
    // 0.9 s still, a 100 ms dropout, then 0.9 s still: no window spans 1 s without a gap.
    StaticInitializer init(StaticInitializerConfig{}, test::euroc_imu_noise());
    for (int64_t t = 0; t < 900'000'000; t += 5'000'000) {
      init.add(still_sample(t, Eigen::Matrix3d::Identity(), b, rng, 0.05));
    }
    for (int64_t t = 1'000'000'000; t < 1'900'000'000; t += 5'000'000) {
      init.add(still_sample(t, Eigen::Matrix3d::Identity(), b, rng, 0.05));
    }
    EXPECT_FALSE(init.initialized());
    EXPECT_EQ(init.add(still_sample(0, Eigen::Matrix3d::Identity(), b, rng, 0.05)),
              StaticInitStatus::kRejected);
  }
}

TEST(StaticInitializer, BadConfigurationNamesTheField) {
  StaticInitializerConfig c;
  c.window_s = 0.0;
  try {
    StaticInitializer init(c, test::euroc_imu_noise());
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("window_s"), std::string::npos) << e.what();
  }
  ImuNoise n = test::euroc_imu_noise();
  n.rate_hz = 0.0;
  EXPECT_THROW(StaticInitializer(StaticInitializerConfig{}, n), std::invalid_argument);
}

// The propagator and the preintegrator share the kinematics: from a state with zero covariance and
// the preintegration bias, propagation must reproduce predict() and map the preintegration
// covariance into the world frame (dv_w = R_i dv, dp_w = R_i dp, dphi unchanged).
TEST(ImuPropagator, AgreesWithPreintegrator) {
  std::mt19937 rng(4);
  std::normal_distribution<double> n(0.0, 1.0);
  ImuBias b;
  b.gyro_rps = {0.01, 0.02, -0.01};
  b.accel_mps2 = {0.05, -0.02, 0.1};
  NavState x0;
  x0.t_ns = 2'000'000'000;
  x0.R_w_i = so3_exp(Eigen::Vector3d(0.2, 0.4, -1.0));
  x0.v_w = {1.0, -0.5, 0.2};
  x0.p_w = {3.0, 2.0, 1.0};
  ImuPreintegrator pre(test::euroc_imu_noise());
  pre.reset(x0.t_ns, x0.t_ns + 800'000'000, b);
  // Without bias random walk the bias stays exactly known, so the 9x9 blocks must agree; with it
  // (prop_rw) the bias blocks grow by sigma_w^2 dt.
  ImuNoise no_walk = test::euroc_imu_noise();
  no_walk.gyro_random_walk = 0.0;
  no_walk.accel_random_walk = 0.0;
  ImuPropagator prop(no_walk);
  prop.reset(x0, b, Matrix15d::Zero());
  ImuPropagator prop_rw(test::euroc_imu_noise());
  prop_rw.reset(x0, b, Matrix15d::Zero());
  Eigen::Vector3d w(0.5, -0.3, 0.2);
  Eigen::Vector3d f(0.3, 0.1, 9.7);
  for (int64_t t = x0.t_ns; t <= x0.t_ns + 800'000'000; t += 5'000'000) {
    w += 0.05 * Eigen::Vector3d(n(rng), n(rng), n(rng));
    f += 0.2 * Eigen::Vector3d(n(rng), n(rng), n(rng));
    pre.add({t, w, f});
    prop.add({t, w, f});
    prop_rw.add({t, w, f});
  }
  ASSERT_TRUE(pre.complete());
  const NavState xp = pre.predict(x0);
  EXPECT_EQ(prop.t_ns(), xp.t_ns);
  EXPECT_LT(so3_log(xp.R_w_i.transpose() * prop.state().R_w_i).norm(), 1e-12);
  EXPECT_LT((xp.v_w - prop.state().v_w).norm(), 1e-10);
  EXPECT_LT((xp.p_w - prop.state().p_w).norm(), 1e-10);
  Matrix9d T = Matrix9d::Identity();
  T.block<3, 3>(kVel, kVel) = x0.R_w_i;
  T.block<3, 3>(kPos, kPos) = x0.R_w_i;
  const Matrix9d mapped = T * pre.covariance() * T.transpose();
  EXPECT_LT((prop.covariance().topLeftCorner<9, 9>() - mapped).norm(), 1e-9 * mapped.norm());
  // Bias random walk grows the bias blocks linearly: sigma_w^2 * 0.8 s.
  EXPECT_EQ((prop.covariance().block<6, 6>(kBg, kBg).norm()), 0.0);
  EXPECT_NEAR(prop_rw.covariance()(kBg, kBg), 1.9393e-05 * 1.9393e-05 * 0.8, 1e-15);
  EXPECT_NEAR(prop_rw.covariance()(kBa, kBa), 3.0e-3 * 3.0e-3 * 0.8, 1e-12);
  // ... and that extra bias uncertainty flows into the navigation states.
  EXPECT_GT(prop_rw.covariance()(kPos, kPos), prop.covariance()(kPos, kPos));
}

TEST(ImuPropagator, InterpolatesStartAndRejectsBadSamples) {
  NavState x0;
  x0.t_ns = 1'002'500'000;  // between samples
  ImuPropagator prop(test::euroc_imu_noise());
  prop.reset(x0, ImuBias{}, Matrix15d::Zero());
  const Eigen::Vector3d up(0.0, 0.0, kStandardGravityMps2);
  EXPECT_EQ(prop.add({1'000'000'000, Eigen::Vector3d::Zero(), up}), ImuPropagationStatus::kStored);
  EXPECT_EQ(prop.add({1'005'000'000, Eigen::Vector3d(NAN, 0, 0), up}),
            ImuPropagationStatus::kRejectedNonFinite);
  EXPECT_EQ(prop.add({1'005'000'000, Eigen::Vector3d::Zero(), up}), ImuPropagationStatus::kPropagated);
  EXPECT_EQ(prop.add({1'005'000'000, Eigen::Vector3d::Zero(), up}), ImuPropagationStatus::kRejectedTime);
  EXPECT_EQ(prop.t_ns(), 1'005'000'000);
  // At rest, level, specific force = -g: the state stays put.
  for (int64_t t = 1'010'000'000; t <= 3'000'000'000; t += 5'000'000) {
    prop.add({t, Eigen::Vector3d::Zero(), up});
  }
  EXPECT_LT(prop.state().p_w.norm(), 1e-12);
  EXPECT_LT(prop.state().v_w.norm(), 1e-12);
  EXPECT_NEAR(static_cast<double>(prop.propagated_ns()) * 1e-9, 1.9975, 1e-12);
  // Covariance grows: position variance from accel white noise and the bias random walk.
  EXPECT_GT(prop.covariance()(kPos, kPos), 0.0);
}

}  // namespace
}  // namespace vio::core
