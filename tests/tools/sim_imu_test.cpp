// IMU synthesis from the motion spline: re-integrating the noise-free readings from the true initial
// state must reproduce the ground-truth trajectory; readings at rest must show gravity.
#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>

#include "vio/core/trajectory/trajectory_io.hpp"
#include "vio/tools/sim/imu_synthesis.hpp"
#include "vio/tools/sim/motion_profile.hpp"
#include "vio/tools/sim/se3_spline.hpp"
#include "vio/tools/sim/so3.hpp"

namespace vio::tools {
namespace {

struct NavState {
  Eigen::Quaterniond q;
  Eigen::Vector3d v, p;
};

// Time derivative of (q, v, p) given the IMU reading: q' = 1/2 q (x) [0, w], v' = R a + g, p' = v.
struct NavDerivative {
  Eigen::Vector4d dq;  // coefficients x y z w
  Eigen::Vector3d dv, dp;
};

NavDerivative derivative(const NavState& s, const ImuReading& r) {
  const Eigen::Quaterniond w(0.0, r.gyro_rps.x(), r.gyro_rps.y(), r.gyro_rps.z());
  NavDerivative d;
  d.dq = 0.5 * (s.q * w).coeffs();
  d.dv = s.q * r.accel_mps2 + Eigen::Vector3d(0.0, 0.0, -kGravityMps2);
  d.dp = s.v;
  return d;
}

NavState advance(const NavState& s, const NavDerivative& d, double h) {
  NavState o;
  o.q.coeffs() = s.q.coeffs() + h * d.dq;
  o.v = s.v + h * d.dv;
  o.p = s.p + h * d.dp;
  return o;
}

// Classical RK4 with the continuous ideal IMU signal; returns the worst position / rotation error
// against the spline's own poses over [t0, t0 + duration].
void reintegrate(const Se3Spline& spline, int64_t t0, double duration_s, double& max_pos_err, double& max_rot_err) {
  const int64_t h_ns = 5'000'000;  // the IMU period at 200 Hz
  const double h = 5e-3;
  const BodyState s0 = spline.evaluate(t0);
  NavState x{s0.q_w_i, s0.v_w_mps, s0.p_w_i_m};
  auto imu_at = [&](int64_t t) { return ideal_imu_reading(spline.evaluate(t)); };
  max_pos_err = 0.0;
  max_rot_err = 0.0;
  const auto steps = static_cast<int64_t>(std::llround(duration_s / h));
  for (int64_t k = 0; k < steps; ++k) {
    const int64_t t = t0 + k * h_ns;
    const ImuReading r0 = imu_at(t), r1 = imu_at(t + h_ns / 2), r2 = imu_at(t + h_ns);
    const NavDerivative k1 = derivative(x, r0);
    const NavDerivative k2 = derivative(advance(x, k1, h / 2), r1);
    const NavDerivative k3 = derivative(advance(x, k2, h / 2), r1);
    const NavDerivative k4 = derivative(advance(x, k3, h), r2);
    x.q.coeffs() += h / 6.0 * (k1.dq + 2.0 * k2.dq + 2.0 * k3.dq + k4.dq);
    x.q.normalize();
    x.v += h / 6.0 * (k1.dv + 2.0 * k2.dv + 2.0 * k3.dv + k4.dv);
    x.p += h / 6.0 * (k1.dp + 2.0 * k2.dp + 2.0 * k3.dp + k4.dp);
    const BodyState truth = spline.evaluate(t + h_ns);
    max_pos_err = std::max(max_pos_err, (x.p - truth.p_w_i_m).norm());
    max_rot_err = std::max(max_rot_err, so3_log(truth.q_w_i.conjugate() * x.q).norm());
  }
}

TEST(SimImu, ReintegratedHandheldProfileReproducesGroundTruth) {
  const MotionProfile m = make_motion_profile("handheld", 14.0, 7);
  const Se3Spline spline = Se3Spline::fit(m.poses, 0.05, 0.0);
  double pos = 0.0, rot = 0.0;
  // Start on a knot (acceleration of a cubic B-spline is piecewise linear with kinks at knots; RK4
  // steps that share the knot grid integrate it to O(h^4)).
  reintegrate(spline, spline.t_begin_ns() + 40 * 50'000'000LL, 10.0, pos, rot);
  EXPECT_LT(pos, 1e-3) << "position drift of the noise-free IMU over 10 s (m)";
  EXPECT_LT(rot, 1e-5) << "rotation drift (rad)";
  // The motion must be non-trivial for the test to mean anything.
  double max_rate = 0.0;
  for (int64_t t = spline.t_begin_ns(); t < spline.t_end_ns(); t += 10'000'000)
    max_rate = std::max(max_rate, spline.evaluate(t).omega_i_rps.norm());
  EXPECT_GT(max_rate, 0.3);
}

TEST(SimImu, ReintegratedEurocV102ReproducesGroundTruth) {
  const std::filesystem::path file = std::filesystem::path(VIO_SHARED_DATA_DIR) / "groundtruth/euroc/V1_02_medium.txt";
  if (!std::filesystem::exists(file)) GTEST_SKIP() << "reference data not found: " << file;
  const core::Trajectory traj = core::read_trajectory(file);
  const Se3Spline spline = Se3Spline::fit(traj.poses, 0.05, 0.025);
  double pos = 0.0, rot = 0.0;
  reintegrate(spline, spline.t_begin_ns() + 200 * 50'000'000LL, 10.0, pos, rot);
  EXPECT_LT(pos, 1e-3);
  EXPECT_LT(rot, 1e-5);
  // The fitted spline stays close to the recorded poses (light smoothing only).
  double worst = 0.0;
  for (std::size_t k = 100; k + 100 < traj.poses.size(); k += 20) {
    worst = std::max(worst, (spline.pose(traj.poses[k].t_ns).translation() - traj.poses[k].position_m).norm());
  }
  EXPECT_LT(worst, 0.02) << "spline vs. V1_02 poses (m)";
}

TEST(SimImu, AtRestAccelerometerReadsGravityAlongBodyUp) {
  const MotionProfile m = make_motion_profile("corridor", 5.0, 3);
  const Se3Spline spline = Se3Spline::fit(m.poses, 0.05, 0.0);
  const ImuReading r = ideal_imu_reading(spline.evaluate(spline.t_begin_ns() + 400'000'000));  // inside the 1 s rest
  EXPECT_NEAR(r.accel_mps2.x(), kGravityMps2, 1e-6);  // EuRoC mounting: body x up
  EXPECT_NEAR(r.accel_mps2.y(), 0.0, 1e-6);
  EXPECT_NEAR(r.accel_mps2.z(), 0.0, 1e-6);
  EXPECT_LT(r.gyro_rps.norm(), 1e-9);
}

TEST(SimImu, CorridorIsPlanarAndNonholonomic) {
  const MotionProfile m = make_motion_profile("corridor", 40.0, 5);
  const Se3Spline spline = Se3Spline::fit(m.poses, 0.05, 0.0);
  double max_z_dev = 0.0, max_side_speed = 0.0, max_speed = 0.0;
  for (int64_t t = spline.t_begin_ns(); t < spline.t_end_ns(); t += 20'000'000) {
    const BodyState s = spline.evaluate(t);
    max_z_dev = std::max(max_z_dev, std::abs(s.p_w_i_m.z() - 0.35));
    const Eigen::Vector3d v_i = s.q_w_i.conjugate() * s.v_w_mps;  // body z forward
    max_side_speed = std::max(max_side_speed, std::hypot(v_i.x(), v_i.y()));
    max_speed = std::max(max_speed, v_i.norm());
  }
  EXPECT_LT(max_z_dev, 1e-9);
  EXPECT_GT(max_speed, 0.7);
  EXPECT_LT(max_side_speed, 0.02 * max_speed) << "velocity must stay along the heading";
}

}  // namespace
}  // namespace vio::tools
