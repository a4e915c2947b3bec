#include "vio/core/frontend/stereo_matcher.hpp"

#include <stdexcept>

#include "vio/core/frontend/pixel_prediction.hpp"
#include "vio/core/frontend/two_point_ransac.hpp"

namespace vio::core {

StereoMatcher::StereoMatcher(const StereoConfig& config, const KltConfig& klt, const CameraModel& cam0,
                             const CameraModel& cam1, const Eigen::Isometry3d& T_c1_c0)
    : config_(config), klt_(klt), cam0_(&cam0), cam1_(&cam1), T_c1_c0_(T_c1_c0) {
  if (!(config_.max_epipolar_error_px > 0.0) || !(config_.max_fb_error_px > 0.0) ||
      !(config_.initial_depth_m > 0.0) || !(config_.min_depth_m >= 0.0)) {
    throw std::invalid_argument(
        "front end stereo: max_epipolar_error_px, max_fb_error_px, initial_depth_m must be > 0, min_depth_m >= 0");
  }
  if (!(T_c1_c0_.translation().norm() > 1e-6)) {
    throw std::invalid_argument("front end stereo: T_c1_c0 has no baseline; a stereo rig needs one");
  }
}

std::size_t StereoMatcher::match(const std::vector<cv::Mat>& pyr0, const std::vector<cv::Mat>& pyr1,
                                 const std::vector<cv::Point2f>& uv0, const std::vector<Eigen::Vector2d>& xy0,
                                 std::vector<StereoObservation>& out) {
  const std::size_t n = uv0.size();
  out.assign(n, StereoObservation{});
  if (n == 0) return 0;
  predict_pixels(*cam0_, *cam1_, T_c1_c0_, config_.initial_depth_m, uv0, uv1_);
  klt_.track(pyr0, pyr1, uv0, uv1_, status_, config_.max_fb_error_px, klt_.config().border_px);
  const Eigen::Matrix3d R = T_c1_c0_.linear();
  const Eigen::Vector3d t = T_c1_c0_.translation();
  const double focal = cam1_->fx();
  std::size_t matched = 0;
  for (std::size_t k = 0; k < n; ++k) {
    if (status_[k] != TrackStatus::kOk) continue;
    const Eigen::Vector2d uv1(uv1_[k].x, uv1_[k].y);
    Eigen::Vector2d xy1;
    if (!cam1_->undistort_to_normalised(uv1, xy1)) continue;
    const double epi_px = epipolar_distance(R, t, xy0[k], xy1) * focal;
    if (epi_px > config_.max_epipolar_error_px) continue;
    // Depths along both rays: d1 x1 = d0 R x0 + t, least squares in (d0, d1).
    Eigen::Matrix<double, 3, 2> A;
    A.col(0) = R * xy0[k].homogeneous();
    A.col(1) = -xy1.homogeneous();
    const Eigen::Vector2d d = (A.transpose() * A).ldlt().solve(-A.transpose() * t);
    if (!(d.x() > config_.min_depth_m) || !(d.y() > config_.min_depth_m)) continue;
    StereoObservation& o = out[k];
    o.valid = true;
    o.uv_px = uv1;
    o.xy = xy1;
    o.epipolar_error_px = epi_px;
    ++matched;
  }
  return matched;
}

}  // namespace vio::core
