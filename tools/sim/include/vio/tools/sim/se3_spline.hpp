#pragma once
// Uniform cumulative cubic B-spline on SO(3) x R^3: the continuous-time body motion the simulator
// samples. C2-continuous, so angular velocity and acceleration (hence gyro and accelerometer
// readings) are continuous and exactly consistent with the poses.
//
// Cumulative form (Kim et al., SIGGRAPH 1995; Lovegrove et al., BMVC 2013; Sommer et al., CVPR 2020):
//   segment i, u = (t - t_i)/dt in [0,1), control points k = i..i+3, b~(u) = C [1 u u^2 u^3]^T with
//   C = 1/6 [6 0 0 0; 5 3 -3 1; 1 3 3 -2; 0 0 0 1]
//   R(t) = R_i prod_{j=1..3} Exp(b~_j d_j),  d_j = Log(R_{i+j-1}^-1 R_{i+j})
//   p(t) = p_i + sum_{j=1..3} b~_j (p_{i+j} - p_{i+j-1})
// Body angular velocity by Sommer et al.'s recursion (eq. 5): with A_j = Exp(b~_j d_j),
//   w_0 = 0,  w_j = A_j^T w_{j-1} + b~'_j d_j.
// The value at u = 0 is centred on control point i+1, so control point k sits at time t0 + (k-1) dt
// and the spline is defined on [t0, t0 + (N-3) dt] for N control points.
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "vio/core/trajectory/trajectory.hpp"

namespace vio::tools {

// Kinematic state of the body (IMU) frame i in the world frame w at one instant.
struct BodyState {
  int64_t t_ns = 0;
  Eigen::Quaterniond q_w_i = Eigen::Quaterniond::Identity();
  Eigen::Vector3d p_w_i_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_w_mps = Eigen::Vector3d::Zero();
  Eigen::Vector3d a_w_mps2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d omega_i_rps = Eigen::Vector3d::Zero();  // angular velocity in the body frame
};

class Se3Spline {
 public:
  // Control points k = 0..N-1 (N >= 4) at times t0_ns + (k-1) dt. Throws std::invalid_argument.
  Se3Spline(int64_t t0_ns, double knot_dt_s, std::vector<Eigen::Quaterniond> q_w_i, std::vector<Eigen::Vector3d> p_w_i);

  // Fits a spline to stamped poses: control points are the poses resampled (lerp / slerp) at the knot
  // times, lightly smoothed by averaging over a window of +-smooth_half_window_s (0: none). The
  // B-spline itself approximates its control polygon (a [1 4 1]/6 filter at the knots), which removes
  // the remaining motion-capture jitter. Throws std::invalid_argument if the poses span < 3 knots.
  static Se3Spline fit(const std::vector<core::StampedPose>& poses, double knot_dt_s, double smooth_half_window_s);

  int64_t t_begin_ns() const { return t0_ns_; }
  int64_t t_end_ns() const;
  double knot_dt_s() const { return dt_s_; }
  std::size_t control_point_count() const { return q_.size(); }

  // Throws std::out_of_range outside [t_begin_ns, t_end_ns].
  BodyState evaluate(int64_t t_ns) const;
  // Pose only (cheaper): for rendering sub-frames.
  Eigen::Isometry3d pose(int64_t t_ns) const;

 private:
  void locate(int64_t t_ns, std::size_t& i, double& u) const;
  int64_t t0_ns_;
  double dt_s_;
  std::vector<Eigen::Quaterniond> q_;
  std::vector<Eigen::Vector3d> p_;
  std::vector<Eigen::Vector3d> d_;  // d_[k] = Log(q_[k-1]^-1 q_[k]), d_[0] unused
};

}  // namespace vio::tools
