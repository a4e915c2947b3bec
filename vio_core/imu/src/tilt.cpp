#include "vio/core/imu/tilt.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

namespace vio::core {

RollPitch roll_pitch_of(const Eigen::Matrix3d& R_w_i) {
  // Last row of Rz Ry Rx = [-sin p, cos p sin r, cos p cos r].
  RollPitch rp;
  rp.roll_rad = std::atan2(R_w_i(2, 1), R_w_i(2, 2));
  rp.pitch_rad = std::atan2(-R_w_i(2, 0), std::hypot(R_w_i(2, 1), R_w_i(2, 2)));
  return rp;
}

Eigen::Matrix3d rotation_from_up_direction(const Eigen::Vector3d& up_i) {
  const Eigen::Vector3d u = up_i.normalized();
  const double roll = std::atan2(u.y(), u.z());
  const double pitch = std::atan2(-u.x(), std::hypot(u.y(), u.z()));
  return (Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

double tilt_angle_between(const Eigen::Matrix3d& R_w_a, const Eigen::Matrix3d& R_w_b) {
  const Eigen::Vector3d ua = R_w_a.row(2).transpose();
  const Eigen::Vector3d ub = R_w_b.row(2).transpose();
  return std::atan2(ua.cross(ub).norm(), ua.dot(ub));
}

}  // namespace vio::core
