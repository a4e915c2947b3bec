#pragma once
// Calibration of one camera as the estimator consumes it: intrinsics, lens distortion, extrinsics to
// the IMU and the camera-to-IMU clock offset. A plain struct; parsers (firmware/config) fill it and
// validate it, CameraModel turns the intrinsic part into projection functions.
#include <array>
#include <string>
#include <string_view>

#include <Eigen/Geometry>

namespace vio::core {

// The projection + distortion combinations Kalibr and EuRoC use with a pinhole camera.
enum class CameraModelType {
  kPinhole,              // no distortion (Kalibr distortion_model: none)
  kPinholeRadtan,        // radial-tangential, [k1 k2 p1 p2] as OpenCV / Kalibr `radtan`
  kPinholeEquidistant,   // Kannala-Brandt, [k1 k2 k3 k4] as Kalibr `equidistant` / cv::fisheye
};

std::string_view to_string(CameraModelType model);

struct CameraCalibration {
  std::string name;  // e.g. "cam0"; used in messages only
  CameraModelType model = CameraModelType::kPinhole;
  int width_px = 0;
  int height_px = 0;
  double fx_px = 0.0;
  double fy_px = 0.0;
  double cx_px = 0.0;
  double cy_px = 0.0;
  // radtan: k1 k2 p1 p2; equidistant: k1 k2 k3 k4; pinhole: all zero.
  std::array<double, 4> distortion{0.0, 0.0, 0.0, 0.0};
  // Maps points from the camera frame into the IMU (body) frame: p_i = T_i_c * p_c.
  Eigen::Isometry3d T_i_c = Eigen::Isometry3d::Identity();
  // Clock offset: t_imu = t_cam + td_s (Kalibr's timeshift_cam_imu has the same sign convention).
  double td_s = 0.0;
  double rate_hz = 0.0;
};

}  // namespace vio::core
