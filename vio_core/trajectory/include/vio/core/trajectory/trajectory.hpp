#pragma once
// A trajectory as the evaluation tools of the field see it: an ordered list of stamped poses.
// Each pose is T_w_b (maps points from the body frame b to the trajectory's world frame w).

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace vio::core {

struct StampedPose {
  // Nanoseconds. For files without timestamps (KITTI) this is the 0-based pose index.
  int64_t t_ns = 0;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();                 // translation of T_w_b
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();      // rotation of T_w_b, Hamilton, unit

  double t_s() const { return static_cast<double>(t_ns) * 1e-9; }
  Eigen::Isometry3d T_w_b() const {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = orientation.toRotationMatrix();
    T.translation() = position_m;
    return T;
  }
};

struct Trajectory {
  std::vector<StampedPose> poses;
  // False for KITTI pose files: t_ns then holds the pose index and association goes by index.
  bool has_timestamps = true;
  // Non-fatal findings of the reader (e.g. a dropped duplicate timestamp), each naming file and line.
  std::vector<std::string> warnings;

  std::size_t size() const { return poses.size(); }
  bool empty() const { return poses.empty(); }
};

}  // namespace vio::core
