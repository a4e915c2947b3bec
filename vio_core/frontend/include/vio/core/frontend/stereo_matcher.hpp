#pragma once
// Left -> right feature matching on an unrectified stereo pair: KLT from cam0 into cam1 with the
// initial guess of each cam0 ray at an assumed depth, a round trip back to cam0, then two checks
// through the calibrated extrinsics T_c1_c0 (no rectification, so the distortion model stays exact):
//   * epipolar: the cam1 point lies on the epipolar line of the cam0 ray, x1^T [t]x R x0 = 0;
//   * cheirality: both rays triangulate in front of both cameras, depth above min_depth_m
//     (rejects matches of the wrong sign of disparity, which the epipolar test alone accepts).
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "vio/core/camera/camera_model.hpp"
#include "vio/core/frontend/front_end_config.hpp"
#include "vio/core/frontend/klt_tracker.hpp"
#include "vio/core/frontend/tracked_frame.hpp"

namespace vio::core {

class StereoMatcher {
 public:
  StereoMatcher(const StereoConfig& config, const KltConfig& klt, const CameraModel& cam0, const CameraModel& cam1,
                const Eigen::Isometry3d& T_c1_c0);

  // For each left feature (uv0[k], undistorted xy0[k]) fills out[k]. Returns the number matched.
  std::size_t match(const std::vector<cv::Mat>& pyr0, const std::vector<cv::Mat>& pyr1,
                    const std::vector<cv::Point2f>& uv0, const std::vector<Eigen::Vector2d>& xy0,
                    std::vector<StereoObservation>& out);

 private:
  StereoConfig config_;
  KltTracker klt_;
  const CameraModel* cam0_;
  const CameraModel* cam1_;
  Eigen::Isometry3d T_c1_c0_;
  std::vector<cv::Point2f> uv1_;
  std::vector<TrackStatus> status_;
};

}  // namespace vio::core
