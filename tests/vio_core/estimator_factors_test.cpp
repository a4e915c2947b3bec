// Numerical-Jacobian checks of every residual of the smoother, and the marginalisation prior against
// marginalising a dense Gaussian.
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "vio/core/estimator/imu_factor.hpp"
#include "vio/core/estimator/inverse_depth_reprojection.hpp"
#include "vio/core/estimator/marginalization_prior.hpp"
#include "vio/core/estimator/non_holonomic_factor.hpp"
#include "vio/core/estimator/wheel_speed_factor.hpp"
#include "vio/core/estimator/window_state.hpp"
#include "vio/core/imu/so3.hpp"

namespace vio::core {
namespace {

Eigen::Matrix3d random_rotation(std::mt19937& rng, double scale = 1.0) {
  std::normal_distribution<double> n(0.0, scale);
  return so3_exp(Eigen::Vector3d(n(rng), n(rng), n(rng)));
}

BodyPose perturbed(const BodyPose& x, int k, double eps) {
  BodyPose y = x;
  if (k < 3) {
    Eigen::Vector3d d = Eigen::Vector3d::Zero();
    d[k] = eps;
    y.R_w_i = x.R_w_i * so3_exp(d);
  } else {
    y.p_w[k - 3] += eps;
  }
  return y;
}

TEST(InverseDepthReprojection, ZeroResidualAtTheTruePoint) {
  std::mt19937 rng(3);
  Eigen::Isometry3d T_i_c = Eigen::Isometry3d::Identity();
  T_i_c.linear() = random_rotation(rng, 0.3);
  T_i_c.translation() = Eigen::Vector3d(0.05, -0.02, 0.01);
  const BodyPose host{random_rotation(rng, 0.2), Eigen::Vector3d(0.1, 0.2, 0.3)};
  const BodyPose target{host.R_w_i * so3_exp(Eigen::Vector3d(0.02, -0.03, 0.05)), Eigen::Vector3d(0.4, 0.1, 0.25)};
  const Eigen::Vector3d b(0.1, -0.05, 1.0);
  const double depth = 4.0;
  // Where the point lands in the target camera.
  const Eigen::Vector3d p_w = host.R_w_i * (T_i_c * (b * depth)) + host.p_w;
  const Eigen::Vector3d p_i = target.R_w_i.transpose() * (p_w - target.p_w);
  const Eigen::Vector3d p_c = T_i_c.inverse() * p_i;
  Eigen::Vector2d r;
  ASSERT_TRUE(inverse_depth_reprojection(host, target, T_i_c, T_i_c, b, 1.0 / depth, p_c.head<2>() / p_c.z(), r));
  EXPECT_LT(r.norm(), 1e-12);
  // Behind the target camera: refused.
  const BodyPose behind{target.R_w_i, p_w + target.R_w_i * (T_i_c.linear() * Eigen::Vector3d(0, 0, 1.0))};
  EXPECT_FALSE(inverse_depth_reprojection(host, behind, T_i_c, T_i_c, b, 1.0 / depth, Eigen::Vector2d::Zero(), r));
}

void check_reprojection_jacobians(const BodyPose& host, const BodyPose& target, const Eigen::Isometry3d& T_i_ch,
                                  const Eigen::Isometry3d& T_i_ct, double rho) {
  const Eigen::Vector3d b(0.12, -0.07, 1.0);
  const Eigen::Vector2d obs(0.05, 0.02);
  Eigen::Vector2d r0;
  ReprojectionJacobians J;
  ASSERT_TRUE(inverse_depth_reprojection(host, target, T_i_ch, T_i_ct, b, rho, obs, r0, &J));
  const double eps = 1e-6;
  for (int k = 0; k < 6; ++k) {
    Eigen::Vector2d rp, rm;
    ASSERT_TRUE(inverse_depth_reprojection(perturbed(host, k, eps), target, T_i_ch, T_i_ct, b, rho, obs, rp));
    ASSERT_TRUE(inverse_depth_reprojection(perturbed(host, k, -eps), target, T_i_ch, T_i_ct, b, rho, obs, rm));
    EXPECT_LT(((rp - rm) / (2 * eps) - J.d_host.col(k)).norm(), 1e-7) << "host column " << k;
    ASSERT_TRUE(inverse_depth_reprojection(host, perturbed(target, k, eps), T_i_ch, T_i_ct, b, rho, obs, rp));
    ASSERT_TRUE(inverse_depth_reprojection(host, perturbed(target, k, -eps), T_i_ch, T_i_ct, b, rho, obs, rm));
    EXPECT_LT(((rp - rm) / (2 * eps) - J.d_target.col(k)).norm(), 1e-7) << "target column " << k;
  }
  Eigen::Vector2d rp, rm;
  ASSERT_TRUE(inverse_depth_reprojection(host, target, T_i_ch, T_i_ct, b, rho + eps, obs, rp));
  ASSERT_TRUE(inverse_depth_reprojection(host, target, T_i_ch, T_i_ct, b, rho - eps, obs, rm));
  EXPECT_LT(((rp - rm) / (2 * eps) - J.d_rho).norm(), 1e-7);
}

TEST(InverseDepthReprojection, JacobiansMatchNumericalDifferentiation) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::Isometry3d T_i_c = Eigen::Isometry3d::Identity();
    T_i_c.linear() = random_rotation(rng, 0.2);
    T_i_c.translation() = Eigen::Vector3d(0.05, -0.02, 0.01);
    const BodyPose host{random_rotation(rng, 0.5), Eigen::Vector3d(0.1, 0.2, 0.3)};
    const BodyPose target{host.R_w_i * random_rotation(rng, 0.05), host.p_w + Eigen::Vector3d(0.3, -0.1, 0.05)};
    check_reprojection_jacobians(host, target, T_i_c, T_i_c, 0.25 + 0.05 * trial);
  }
  // rho = 0 (a point at infinity) stays differentiable.
  const BodyPose host{Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero()};
  const BodyPose target{so3_exp(Eigen::Vector3d(0.01, 0.02, 0.0)), Eigen::Vector3d(0.5, 0, 0)};
  check_reprojection_jacobians(host, target, Eigen::Isometry3d::Identity(), Eigen::Isometry3d::Identity(), 0.0);
}

TEST(InverseDepthReprojection, StereoAtTheAnchorDependsOnlyOnDepth) {
  // Same body state, two cameras: the residual is independent of that state, so the two Jacobians
  // cancel when added (what the smoother does for a stereo observation at the host).
  std::mt19937 rng(5);
  Eigen::Isometry3d T_i_c0 = Eigen::Isometry3d::Identity(), T_i_c1 = Eigen::Isometry3d::Identity();
  T_i_c1.translation() = Eigen::Vector3d(0.0, -0.11, 0.0);
  const BodyPose x{random_rotation(rng), Eigen::Vector3d(1, 2, 3)};
  Eigen::Vector2d r;
  ReprojectionJacobians J;
  ASSERT_TRUE(inverse_depth_reprojection(x, x, T_i_c0, T_i_c1, Eigen::Vector3d(0.1, 0, 1), 0.2, Eigen::Vector2d(0.12, 0), r, &J));
  EXPECT_LT((J.d_host + J.d_target).norm(), 1e-12);
  EXPECT_GT(J.d_rho.norm(), 0.05);  // the 0.11 m baseline makes depth observable
  check_reprojection_jacobians(x, x, T_i_c0, T_i_c1, 0.2);
}

TEST(InverseDepthReprojection, ExtrinsicJacobianMatchesNumericalDifferentiation) {
  // r as a function of cam0's extrinsic coordinates xi = [theta; dt] (T_i_c0 = (Exp(theta) R_cal,
  // t_cal + dt), T_i_c1 = T_i_c0 T_c0_c1): host cam0 in one frame, target cam0 or cam1 in another or
  // (stereo at the anchor) the same one. The chain d r / d host M_host + d r / d target M_target
  // against central differences in each coordinate, at a theta far from zero (Jl matters).
  std::mt19937 rng(23);
  const Eigen::Vector3d b(0.12, -0.07, 1.0);
  const Eigen::Vector2d obs(0.05, 0.02);
  for (int trial = 0; trial < 30; ++trial) {
    Eigen::Isometry3d T_cal = Eigen::Isometry3d::Identity(), T_c0_c1 = Eigen::Isometry3d::Identity();
    T_cal.linear() = random_rotation(rng, 0.3);
    T_cal.translation() = Eigen::Vector3d(0.05, -0.02, 0.01);
    T_c0_c1.linear() = random_rotation(rng, 0.02);
    T_c0_c1.translation() = Eigen::Vector3d(0.11, 0.002, -0.001);
    const Eigen::Vector3d theta = 0.2 * so3_log(random_rotation(rng));
    const Eigen::Vector3d dt(0.01, 0.02, -0.015);
    const BodyPose host{random_rotation(rng, 0.5), Eigen::Vector3d(0.1, 0.2, 0.3)};
    const bool anchor = trial % 3 == 2;
    const BodyPose target =
        anchor ? host : BodyPose{host.R_w_i * random_rotation(rng, 0.05), host.p_w + Eigen::Vector3d(0.3, -0.1, 0.05)};
    const bool cam1 = anchor || trial % 3 == 1;
    auto residual = [&](const Eigen::Matrix<double, 6, 1>& xi, Eigen::Vector2d& r, ReprojectionJacobians* J) {
      Eigen::Isometry3d T_i_c0 = Eigen::Isometry3d::Identity();
      T_i_c0.linear() = so3_exp(xi.head<3>()) * T_cal.linear();
      T_i_c0.translation() = T_cal.translation() + xi.tail<3>();
      const Eigen::Isometry3d T_i_ct = cam1 ? T_i_c0 * T_c0_c1 : T_i_c0;
      return inverse_depth_reprojection(host, target, T_i_c0, T_i_ct, b, 0.3, obs, r, J);
    };
    Eigen::Matrix<double, 6, 1> xi0;
    xi0 << theta, dt;
    Eigen::Vector2d r0;
    ReprojectionJacobians J;
    ASSERT_TRUE(residual(xi0, r0, &J));
    Eigen::Matrix<double, 2, 6> J_xi = J.d_host * extrinsic_pose_jacobian(host, theta, xi0.tail<3>() + T_cal.translation());
    J_xi.noalias() += J.d_target * extrinsic_pose_jacobian(target, theta, xi0.tail<3>() + T_cal.translation());
    const double eps = 1e-6;
    for (int k = 0; k < 6; ++k) {
      Eigen::Matrix<double, 6, 1> d = Eigen::Matrix<double, 6, 1>::Zero();
      d[k] = eps;
      Eigen::Vector2d rp, rm;
      ASSERT_TRUE(residual(xi0 + d, rp, nullptr));
      ASSERT_TRUE(residual(xi0 - d, rm, nullptr));
      EXPECT_LT(((rp - rm) / (2 * eps) - J_xi.col(k)).norm(), 1e-7) << "trial " << trial << " column " << k;
    }
    // Stereo at the anchor depends on the extrinsic only through the rig, which moves with it.
    if (anchor) {
      EXPECT_LT(J_xi.norm(), 1e-9);
    }
  }
}

TEST(InverseDepthReprojection, PreparedHostAndTargetGiveTheSameResidualAndJacobians) {
  // The smoother's linearisation path (host and target parts computed once) against the reference
  // function, mono and stereo-at-the-anchor, and the same refusal behind the camera.
  std::mt19937 rng(17);
  std::normal_distribution<double> n(0.0, 1.0);
  int compared = 0;
  for (int trial = 0; trial < 50; ++trial) {
    Eigen::Isometry3d T_i_ch = Eigen::Isometry3d::Identity(), T_i_ct = Eigen::Isometry3d::Identity();
    T_i_ch.linear() = random_rotation(rng, 0.3);
    T_i_ch.translation() = Eigen::Vector3d(0.05, -0.02, 0.01);
    T_i_ct.linear() = trial % 2 == 0 ? T_i_ch.linear() : random_rotation(rng, 0.3);
    T_i_ct.translation() = Eigen::Vector3d(0.05, -0.13, 0.02);
    const BodyPose host{random_rotation(rng), Eigen::Vector3d(n(rng), n(rng), n(rng))};
    const BodyPose target = trial % 5 == 0 ? host
                                           : BodyPose{host.R_w_i * random_rotation(rng, 0.1),
                                                      host.p_w + 0.3 * Eigen::Vector3d(n(rng), n(rng), n(rng))};
    const Eigen::Vector3d b(0.2 * n(rng), 0.2 * n(rng), 1.0);
    const double rho = trial == 3 ? 0.0 : 0.1 + 0.02 * trial;
    const Eigen::Vector2d obs(0.1 * n(rng), 0.1 * n(rng));
    Eigen::Vector2d r_ref, r;
    ReprojectionJacobians J_ref, J;
    const bool ok_ref = inverse_depth_reprojection(host, target, T_i_ch, T_i_ct, b, rho, obs, r_ref, &J_ref);
    const ReprojectionHost h = make_reprojection_host(host, T_i_ch, b, rho);
    const ReprojectionTarget t = make_reprojection_target(target, T_i_ct);
    ASSERT_EQ(inverse_depth_reprojection(h, t, obs, r, &J), ok_ref) << "trial " << trial;
    if (!ok_ref) continue;
    ++compared;
    EXPECT_LT((r - r_ref).norm(), 1e-12 * (1.0 + r_ref.norm())) << "trial " << trial;
    EXPECT_LT((J.d_host - J_ref.d_host).norm(), 1e-10 * (1.0 + J_ref.d_host.norm())) << "trial " << trial;
    EXPECT_LT((J.d_target - J_ref.d_target).norm(), 1e-10 * (1.0 + J_ref.d_target.norm())) << "trial " << trial;
    EXPECT_LT((J.d_rho - J_ref.d_rho).norm(), 1e-10 * (1.0 + J_ref.d_rho.norm())) << "trial " << trial;
    Eigen::Vector2d r_cost;
    ASSERT_TRUE(inverse_depth_reprojection(h, t, obs, r_cost));
    // The same residual without Jacobians; not bit-equal everywhere (aarch64's fused multiply-adds
    // contract the two paths differently).
    EXPECT_LT((r_cost - r).norm(), 1e-14 * (1.0 + r.norm())) << "trial " << trial;
  }
  EXPECT_GT(compared, 25);  // most random points are in front of the target camera
  // Behind the target camera: both refuse.
  const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  const BodyPose host{Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero()};
  const BodyPose ahead{Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 5.0)};  // 1 m past the point at 4 m
  Eigen::Vector2d r;
  EXPECT_FALSE(inverse_depth_reprojection(host, ahead, I, I, Eigen::Vector3d(0, 0, 1), 0.25, Eigen::Vector2d::Zero(), r));
  EXPECT_FALSE(inverse_depth_reprojection(make_reprojection_host(host, I, Eigen::Vector3d(0, 0, 1), 0.25),
                                          make_reprojection_target(ahead, I), Eigen::Vector2d::Zero(), r));
}

WindowState random_state(std::mt19937& rng, int64_t t_ns) {
  std::normal_distribution<double> n(0.0, 1.0);
  WindowState x;
  x.nav.t_ns = t_ns;
  x.nav.R_w_i = random_rotation(rng);
  x.nav.p_w = Eigen::Vector3d(n(rng), n(rng), n(rng));
  x.nav.v_w = Eigen::Vector3d(n(rng), n(rng), n(rng));
  x.bias.gyro_rps = 0.01 * Eigen::Vector3d(n(rng), n(rng), n(rng));
  x.bias.accel_mps2 = 0.1 * Eigen::Vector3d(n(rng), n(rng), n(rng));
  return x;
}

TEST(WindowState, PlusAndMinusAreInverse) {
  std::mt19937 rng(2);
  const WindowState x = random_state(rng, 0);
  Vector15d d;
  for (int k = 0; k < kStateDim; ++k) d[k] = 0.1 * (k - 7);
  WindowState y = x;
  state_plus(y, d);
  EXPECT_LT((state_minus(y, x) - d).norm(), 1e-12);
}

TEST(ImuFactor, JacobiansMatchNumericalDifferentiation) {
  std::mt19937 rng(9);
  ImuNoise noise{1.7e-4, 1.9e-5, 2e-3, 3e-3, 200.0};
  ImuPreintegrator p(noise);
  ImuBias lin;
  lin.gyro_rps = Eigen::Vector3d(0.01, -0.02, 0.005);
  lin.accel_mps2 = Eigen::Vector3d(0.1, 0.05, -0.1);
  ASSERT_TRUE(p.reset(0, 100'000'000, lin));
  for (int k = 0; k <= 20; ++k) {
    ImuMeasurement m;
    m.t_ns = k * 5'000'000;
    m.gyro_rps = Eigen::Vector3d(0.3 * std::sin(k * 0.3), 0.2, -0.1 * k * 0.1);
    m.accel_mps2 = Eigen::Vector3d(0.5, -0.2 * std::cos(k * 0.2), 9.81);
    p.add(m);
  }
  ASSERT_TRUE(p.complete());
  const WindowState xi = random_state(rng, 0), xj = random_state(rng, 100'000'000);
  ImuFactorLinearization lin0;
  const double chi2 = linearize_imu_factor(p, noise, xi, xj, lin0);
  EXPECT_NEAR(chi2, lin0.residual.dot(lin0.information * lin0.residual), 1e-9 * chi2);
  const double eps = 1e-6;
  for (int k = 0; k < kStateDim; ++k) {
    Vector15d d = Vector15d::Zero();
    d[k] = eps;
    ImuFactorLinearization lp, lm;
    WindowState a = xi, b = xi;
    state_plus(a, d);
    state_plus(b, -d);
    linearize_imu_factor(p, noise, a, xj, lp, false);
    linearize_imu_factor(p, noise, b, xj, lm, false);
    EXPECT_LT(((lp.residual - lm.residual) / (2 * eps) - lin0.d_state_i.col(k)).norm(), 1e-5) << "state i column " << k;
    a = xj;
    b = xj;
    state_plus(a, d);
    state_plus(b, -d);
    linearize_imu_factor(p, noise, xi, a, lp, false);
    linearize_imu_factor(p, noise, xi, b, lm, false);
    EXPECT_LT(((lp.residual - lm.residual) / (2 * eps) - lin0.d_state_j.col(k)).norm(), 1e-5) << "state j column " << k;
  }
  // Bias random walk information: 1 / (sigma^2 dt).
  EXPECT_NEAR(lin0.information(kBg, kBg), 1.0 / (1.9e-5 * 1.9e-5 * 0.1), 1e-3 * lin0.information(kBg, kBg));
}

TEST(NonHolonomicFactor, ResidualAndJacobians) {
  // The sim's mounting (body x up, y right, z forward), the axle 0.3 m behind and 0.2 m below the IMU.
  NonHolonomicConfig c;
  c.enabled = true;
  c.forward_i = Eigen::Vector3d::UnitZ();
  c.up_i = Eigen::Vector3d::UnitX();
  c.p_i_v_m = Eigen::Vector3d(-0.2, 0.0, -0.3);
  c.sigma_mps = 0.1;
  ASSERT_STREQ(non_holonomic_config_error(c), "");
  std::mt19937 rng(13);
  const WindowState x = random_state(rng, 0);
  const Eigen::Vector3d gyro(0.1, -0.3, 0.2);
  NonHolonomicLinearization lin;
  linearize_non_holonomic_factor(c, x, gyro, lin);
  const double eps = 1e-6;
  for (int k = 0; k < kStateDim; ++k) {
    Vector15d d = Vector15d::Zero();
    d[k] = eps;
    WindowState a = x, b = x;
    state_plus(a, d);
    state_plus(b, -d);
    NonHolonomicLinearization la, lb;
    linearize_non_holonomic_factor(c, a, gyro, la, false);
    linearize_non_holonomic_factor(c, b, gyro, lb, false);
    EXPECT_LT(((la.residual - lb.residual) / (2 * eps) - lin.d_state.col(k)).norm(), 1e-6) << "column " << k;
  }
  // A body driving forward while turning about the axle: zero residual at the axle, and the IMU's
  // own sideways speed (0.3 m lever arm x 0.5 rad/s) is what the lever arm removes.
  WindowState drive;
  drive.nav.R_w_i = Eigen::Matrix3d::Identity();
  const Eigen::Vector3d w(0.5, 0.0, 0.0);  // yaw rate about up (body x)
  drive.nav.v_w = 1.0 * c.forward_i - w.cross(c.p_i_v_m);  // axle velocity 1 m/s forward
  EXPECT_LT(linearize_non_holonomic_factor(c, drive, w, lin, false), 1e-20);
  NonHolonomicConfig no_arm = c;
  no_arm.p_i_v_m.setZero();
  EXPECT_NEAR(std::sqrt(linearize_non_holonomic_factor(no_arm, drive, w, lin, false)), 0.15 / 0.1, 1e-12);
  NonHolonomicConfig bad = c;
  bad.up_i = Eigen::Vector3d(0.0, 0.0, 1.0);
  EXPECT_STRNE(non_holonomic_config_error(bad), "") << "forward and up parallel";
  bad = c;
  bad.sigma_mps = 0.0;
  EXPECT_STRNE(non_holonomic_config_error(bad), "");
}

TEST(WheelSpeedFactor, ResidualAndJacobians) {
  // The sim's mounting as above (body x up, y right, z forward), the axle 0.3 m behind and 0.2 m
  // below the IMU; the non-holonomic factor itself is off (the wheel speed uses only its geometry).
  NonHolonomicConfig g;
  g.forward_i = Eigen::Vector3d::UnitZ();
  g.up_i = Eigen::Vector3d::UnitX();
  g.p_i_v_m = Eigen::Vector3d(-0.2, 0.0, -0.3);
  WheelSpeedConfig c;
  c.enabled = true;
  c.sigma_mps = 0.04;
  c.scale = 1.1;
  ASSERT_STREQ(wheel_speed_config_error(c, g), "");
  std::mt19937 rng(17);
  const WindowState x = random_state(rng, 0);
  const Eigen::Vector3d gyro(0.1, -0.3, 0.2);
  const double speed = 0.8;
  WheelSpeedLinearization lin;
  linearize_wheel_speed_factor(c, g, x, gyro, speed, lin);
  EXPECT_GT(lin.d_state.norm(), 1.0) << "a Jacobian to check";
  const double eps = 1e-6;
  for (int k = 0; k < kStateDim; ++k) {
    Vector15d d = Vector15d::Zero();
    d[k] = eps;
    WindowState a = x, b = x;
    state_plus(a, d);
    state_plus(b, -d);
    WheelSpeedLinearization la, lb;
    linearize_wheel_speed_factor(c, g, a, gyro, speed, la, false);
    linearize_wheel_speed_factor(c, g, b, gyro, speed, lb, false);
    EXPECT_NEAR((la.residual - lb.residual) / (2 * eps), lin.d_state[k], 1e-6) << "column " << k;
  }
  // Driving forward at 1 m/s at the axle while turning at 0.5 rad/s: the IMU's own forward speed
  // differs (lever arm), the axle's is what the wheels report, times the calibration's scale.
  WindowState drive;
  drive.nav.R_w_i = Eigen::Matrix3d::Identity();
  const Eigen::Vector3d w(0.5, 0.0, 0.0);  // yaw rate about up (body x)
  drive.nav.v_w = 1.0 * g.forward_i - w.cross(g.p_i_v_m);
  EXPECT_LT(linearize_wheel_speed_factor(c, g, drive, w, 1.0 / c.scale, lin, false), 1e-20);
  EXPECT_NEAR(lin.residual, 0.0, 1e-12);
  linearize_wheel_speed_factor(c, g, drive, w, 0.9 / c.scale, lin, false);
  EXPECT_NEAR(lin.residual, 0.1 / c.sigma_mps, 1e-9) << "faster than the wheels say: positive residual";
  // The non-holonomic rows at the same state are zero: the two factors measure one axle velocity.
  NonHolonomicConfig nhc = g;
  nhc.enabled = true;
  NonHolonomicLinearization nl;
  EXPECT_LT(linearize_non_holonomic_factor(nhc, drive, w, nl, false), 1e-20);
}

TEST(WheelSpeedFactor, ConfigurationErrorsNameTheField) {
  const NonHolonomicConfig g;
  WheelSpeedConfig c;
  c.sigma_mps = -1.0;
  EXPECT_STREQ(wheel_speed_config_error(c, g), "") << "disabled: not checked";
  c.enabled = true;
  EXPECT_NE(std::string(wheel_speed_config_error(c, g)).find("sigma_mps"), std::string::npos);
  c = WheelSpeedConfig{};
  c.enabled = true;
  c.max_gap_s = 0.0;
  EXPECT_NE(std::string(wheel_speed_config_error(c, g)).find("max_gap_s"), std::string::npos);
  c.max_gap_s = std::nan("");
  EXPECT_NE(std::string(wheel_speed_config_error(c, g)).find("max_gap_s"), std::string::npos);
  c = WheelSpeedConfig{};
  c.enabled = true;
  c.scale = std::numeric_limits<double>::infinity();
  EXPECT_NE(std::string(wheel_speed_config_error(c, g)).find("scale"), std::string::npos);
  c.scale = 0.0;
  EXPECT_NE(std::string(wheel_speed_config_error(c, g)).find("scale"), std::string::npos);
  c.scale = 1.0;
  NonHolonomicConfig bad = g;
  bad.forward_i = Eigen::Vector3d(1.0, 1.0, 0.0);
  EXPECT_NE(std::string(wheel_speed_config_error(c, bad)).find("forward_i"), std::string::npos);
  bad = g;
  bad.p_i_v_m.x() = std::nan("");
  EXPECT_NE(std::string(wheel_speed_config_error(c, bad)).find("p_i_v_m"), std::string::npos);
  EXPECT_STREQ(wheel_speed_config_error(c, g), "");
}

// A random Gaussian in information form: H = M M^T + I (positive definite), b ~ N(0, 1).
void random_information(std::mt19937& rng, int D, Eigen::MatrixXd& H, Eigen::VectorXd& b) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::MatrixXd M(D, D);
  for (int i = 0; i < D; ++i) {
    for (int j = 0; j < D; ++j) M(i, j) = n(rng);
  }
  H = M * M.transpose() + Eigen::MatrixXd::Identity(D, D);
  b.resize(D);
  for (int i = 0; i < D; ++i) b[i] = n(rng);
}

TEST(MarginalizationPrior, SchurComplementEqualsMarginalCovariance) {
  // Information of a random Gaussian over 3 states; marginalising the middle one must leave the
  // inverse of the covariance's outer blocks.
  std::mt19937 rng(4);
  const int D = 3 * kStateDim;
  Eigen::MatrixXd H;
  Eigen::VectorXd b;
  random_information(rng, D, H, b);
  std::vector<WindowState> x0{random_state(rng, 0), random_state(rng, 1), random_state(rng, 2)};
  MarginalizationPrior prior(4);
  prior.set(3, H, b, x0.data());
  prior.marginalize_frame(1);
  ASSERT_EQ(prior.frames(), 2);
  EXPECT_EQ(prior.linearization_point(1).nav.t_ns, 2);

  const Eigen::MatrixXd P = H.inverse();
  Eigen::MatrixXd P_kept(2 * kStateDim, 2 * kStateDim);
  P_kept << P.topLeftCorner(kStateDim, kStateDim), P.topRightCorner(kStateDim, kStateDim),
      P.bottomLeftCorner(kStateDim, kStateDim), P.bottomRightCorner(kStateDim, kStateDim);
  Eigen::MatrixXd H_sys = Eigen::MatrixXd::Zero(2 * kStateDim, 2 * kStateDim);
  Eigen::VectorXd b_sys = Eigen::VectorXd::Zero(2 * kStateDim);
  Eigen::Ref<Eigen::MatrixXd> Hr = H_sys;
  Eigen::Ref<Eigen::VectorXd> br = b_sys;
  std::vector<WindowState> kept{x0[0], x0[2]};
  EXPECT_NEAR(prior.evaluate(kept.data(), nullptr, &Hr, &br), 0.0, 1e-12);  // at x0: no energy, gradient b'
  EXPECT_LT((H_sys.inverse() - P_kept).norm(), 1e-8 * P_kept.norm());
  // The minimiser of the marginal equals that of the joint: -H^-1 b restricted to the kept blocks.
  const Eigen::VectorXd joint = -P * b;
  const Eigen::VectorXd marg = -H_sys.ldlt().solve(b_sys);
  EXPECT_LT((marg.head(kStateDim) - joint.head(kStateDim)).norm(), 1e-8);
  EXPECT_LT((marg.tail(kStateDim) - joint.tail(kStateDim)).norm(), 1e-8);
}

TEST(MarginalizationPrior, AGlobalParameterSurvivesMarginalisationAndLandsAtItsSystemIndex) {
  // Three states and one global (the time offset) trailing them. Marginalising the first state must
  // leave the inverse of the covariance over [state 1, state 2, global]; evaluated into a system
  // that holds one more frame than the prior, the global's rows and columns land at the index given
  // and nothing lands in the extra frame's block.
  std::mt19937 rng(6);
  const int D = 3 * kStateDim + 1;
  Eigen::MatrixXd H;
  Eigen::VectorXd b;
  random_information(rng, D, H, b);
  std::vector<WindowState> x0{random_state(rng, 0), random_state(rng, 1), random_state(rng, 2)};
  const double td0 = 0.004;
  MarginalizationPrior prior(4, 1);
  ASSERT_EQ(prior.global_dims(), 1);
  prior.set(3, H, b, x0.data(), &td0);
  prior.marginalize_frame(0);
  ASSERT_EQ(prior.frames(), 2);
  EXPECT_DOUBLE_EQ(prior.global_linearization_point(0), td0);

  const Eigen::MatrixXd P_kept = H.inverse().bottomRightCorner(D - kStateDim, D - kStateDim);
  const int S = 3 * kStateDim + 1;  // system: 3 frames, the global at 45
  Eigen::MatrixXd H_sys = Eigen::MatrixXd::Zero(S, S);
  Eigen::VectorXd b_sys = Eigen::VectorXd::Zero(S);
  Eigen::Ref<Eigen::MatrixXd> Hr = H_sys;
  Eigen::Ref<Eigen::VectorXd> br = b_sys;
  std::vector<WindowState> kept{x0[1], x0[2]};
  EXPECT_NEAR(prior.evaluate(kept.data(), &td0, &Hr, &br, 3 * kStateDim), 0.0, 1e-12);
  EXPECT_EQ(H_sys.block(2 * kStateDim, 0, kStateDim, S).norm(), 0.0) << "the prior's frames are 0 and 1";
  Eigen::MatrixXd H_prior(2 * kStateDim + 1, 2 * kStateDim + 1);
  H_prior << H_sys.topLeftCorner(2 * kStateDim, 2 * kStateDim), H_sys.block(0, S - 1, 2 * kStateDim, 1),
      H_sys.block(S - 1, 0, 1, 2 * kStateDim), H_sys(S - 1, S - 1);
  EXPECT_LT((H_prior.inverse() - P_kept).norm(), 1e-8 * P_kept.norm());
  // The global's energy: moved by 1 ms off its linearisation point, 1/2 H_gg dg^2 + b_g dg.
  Eigen::VectorXd e = Eigen::VectorXd::Zero(2 * kStateDim + 1);
  e[2 * kStateDim] = 1e-3;
  Eigen::VectorXd b_prior(2 * kStateDim + 1);
  b_prior << b_sys.head(2 * kStateDim), b_sys[S - 1];
  const double td = td0 + 1e-3;
  EXPECT_NEAR(prior.evaluate(kept.data(), &td), b_prior.dot(e) + 0.5 * e.dot(H_prior * e), 1e-12);
  // A prior from a covariance needs the global's sigma.
  MarginalizationPrior start(2, 1);
  EXPECT_FALSE(start.set_from_covariance(x0[0], Matrix15d::Identity()));
  const double sigma = 0.02;
  ASSERT_TRUE(start.set_from_covariance(x0[0], Matrix15d::Identity(), &td0, &sigma));
  const double off = td0 + 0.01;
  EXPECT_NEAR(start.evaluate(x0.data(), &off), 0.5 * 0.01 * 0.01 / (sigma * sigma), 1e-12);
}

TEST(MarginalizationPrior, EnergyIsQuadraticInTheTangent) {
  std::mt19937 rng(8);
  const WindowState x0 = random_state(rng, 0);
  Matrix15d P = Matrix15d::Identity() * 0.04;
  MarginalizationPrior prior(2);
  ASSERT_TRUE(prior.set_from_covariance(x0, P));
  WindowState x = x0;
  Vector15d d = Vector15d::Constant(0.1);
  state_plus(x, d);
  // 1/2 d^T P^-1 d = 1/2 * 15 * 0.01 / 0.04.
  EXPECT_NEAR(prior.evaluate(&x), 0.5 * 15 * 0.01 / 0.04, 1e-9);
  Matrix15d not_pd = Matrix15d::Zero();
  EXPECT_FALSE(prior.set_from_covariance(x0, not_pd));
}

}  // namespace
}  // namespace vio::core
