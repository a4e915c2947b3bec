#include "vio/core/frontend/pixel_prediction.hpp"

namespace vio::core {

void predict_pixels(const CameraModel& cam_a, const CameraModel& cam_b, const Eigen::Isometry3d& T_b_a, double depth_m,
                    const std::vector<cv::Point2f>& uv_a, std::vector<cv::Point2f>& uv_b) {
  uv_b.resize(uv_a.size());
  for (std::size_t k = 0; k < uv_a.size(); ++k) {
    Eigen::Vector2d xy;
    uv_b[k] = uv_a[k];
    if (!cam_a.undistort_to_normalised({uv_a[k].x, uv_a[k].y}, xy)) continue;
    const Eigen::Vector3d p_a(xy.x() * depth_m, xy.y() * depth_m, depth_m);
    Eigen::Vector2d uv;
    if (!cam_b.project(T_b_a * p_a, uv)) continue;
    uv_b[k] = cv::Point2f(static_cast<float>(uv.x()), static_cast<float>(uv.y()));
  }
}

}  // namespace vio::core
