#pragma once
// Two cameras sharing one IMU. The relative pose is derived from the two T_i_c so that there is a
// single source of truth for the extrinsics (parsers check any stored cam-to-cam transform against it).
#include <Eigen/Geometry>

#include "vio/core/camera/camera_calibration.hpp"

namespace vio::core {

struct StereoRig {
  CameraCalibration cam0;
  CameraCalibration cam1;

  // Maps cam0 points into cam1 (Kalibr's T_cn_cnm1 for cam1).
  Eigen::Isometry3d T_c1_c0() const { return cam1.T_i_c.inverse() * cam0.T_i_c; }
  double baseline_m() const { return T_c1_c0().translation().norm(); }
};

}  // namespace vio::core
