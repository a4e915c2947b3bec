#pragma once
// Where a pixel of camera a lands in camera b, for KLT initial guesses:
//   uv_b = project_b( R_b_a * unproject_a(uv_a) * d + t_b_a )
// For the frame-to-frame guess T_b_a is the gyro rotation only (t = 0, depth irrelevant): under pure
// rotation the image motion is depth-independent, and rotation is what moves features far at 20 Hz
// (1 rad/s at f = 458 px is 23 px/frame; walking-speed translation at 3 m depth is ~8 px/frame).
// For stereo T_b_a is the rig extrinsic T_c1_c0 and d an assumed depth.
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core/types.hpp>

#include "vio/core/camera/camera_model.hpp"

namespace vio::core {

// uv_b is resized to uv_a's size; a point that does not project (behind camera b, outside the
// distortion's valid region) keeps its uv_a as the guess.
void predict_pixels(const CameraModel& cam_a, const CameraModel& cam_b, const Eigen::Isometry3d& T_b_a, double depth_m,
                    const std::vector<cv::Point2f>& uv_a, std::vector<cv::Point2f>& uv_b);

inline void predict_pixels_under_rotation(const CameraModel& cam, const Eigen::Matrix3d& R_c1_c0,
                                          const std::vector<cv::Point2f>& uv0, std::vector<cv::Point2f>& uv1) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R_c1_c0;
  predict_pixels(cam, cam, T, 1.0, uv0, uv1);
}

}  // namespace vio::core
