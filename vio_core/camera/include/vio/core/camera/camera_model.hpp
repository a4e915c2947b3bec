#pragma once
// Pinhole projection with one of the lens distortions of CameraModelType. A tagged value type, not a
// class hierarchy: the estimator calls project() per feature, so dispatch is one predictable switch,
// everything is fixed-size Eigen and nothing allocates after construction.
//
//   p_c = (X, Y, Z) -> x = (X/Z, Y/Z) -> x_d = distort(x) -> uv = (fx x_d + cx, fy y_d + cy)
#include <Eigen/Core>

#include "vio/core/camera/camera_calibration.hpp"
#include "vio/core/camera/equidistant_distortion.hpp"
#include "vio/core/camera/radtan_distortion.hpp"

namespace vio::core {

class CameraModel {
 public:
  // Points closer to the image plane than this (in the camera's z, metres for metric points, or the
  // z of a unit bearing) are treated as behind the camera: 1e-6 is 89.9999 deg off-axis.
  static constexpr double kMinDepth = 1e-6;

  // Throws std::invalid_argument when the intrinsics are unusable (non-positive or non-finite focal
  // length, non-positive image size, non-finite coefficients). Startup-time only.
  explicit CameraModel(const CameraCalibration& calibration);

  // Projects a point in the camera frame to pixels. Returns false when the point is behind the camera
  // or outside the region where the distortion model is invertible (uv is then unspecified). Landing
  // outside the image is not an error here; use in_image(). J_uv_p = d uv / d p_c (analytic).
  bool project(const Eigen::Vector3d& p_c, Eigen::Vector2d& uv,
               Eigen::Matrix<double, 2, 3>* J_uv_p = nullptr) const;

  // Pixel -> normalised undistorted coordinates (x, y) with z = 1. Iterative (bounded Gauss-Newton);
  // returns the converged flag, xy holds the last iterate either way.
  bool undistort_to_normalised(const Eigen::Vector2d& uv, Eigen::Vector2d& xy) const;

  // Pixel -> unit bearing in the camera frame. *converged (if given) reports whether the iterative
  // undistortion converged inside the valid region.
  Eigen::Vector3d unproject(const Eigen::Vector2d& uv, bool* converged = nullptr) const;

  // Normalised undistorted -> pixel, with d uv / d xy.
  Eigen::Vector2d distort_normalised(const Eigen::Vector2d& xy, Eigen::Matrix2d* J_uv_xy = nullptr) const;
  bool is_valid_normalised(const Eigen::Vector2d& xy) const;

  bool in_image(const Eigen::Vector2d& uv, double border_px = 0.0) const {
    return uv.x() >= border_px && uv.y() >= border_px && uv.x() <= width_ - 1.0 - border_px &&
           uv.y() <= height_ - 1.0 - border_px;
  }

  CameraModelType type() const { return type_; }
  int width_px() const { return static_cast<int>(width_); }
  int height_px() const { return static_cast<int>(height_); }
  double fx() const { return fx_; }
  double fy() const { return fy_; }
  double cx() const { return cx_; }
  double cy() const { return cy_; }

 private:
  CameraModelType type_;
  double width_;
  double height_;
  double fx_, fy_, cx_, cy_;
  RadtanDistortion radtan_;
  EquidistantDistortion equidistant_;
};

}  // namespace vio::core
