#include "vio/core/camera/camera_model.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace vio::core {
namespace {

void require(bool ok, const CameraCalibration& c, const char* what) {
  if (!ok) {
    throw std::invalid_argument("camera '" + c.name + "' (" + std::string(to_string(c.model)) +
                                "): " + what);
  }
}

}  // namespace

CameraModel::CameraModel(const CameraCalibration& c)
    : type_(c.model),
      width_(static_cast<double>(c.width_px)),
      height_(static_cast<double>(c.height_px)),
      fx_(c.fx_px),
      fy_(c.fy_px),
      cx_(c.cx_px),
      cy_(c.cy_px) {
  require(c.width_px > 0 && c.height_px > 0, c, "image size must be positive");
  require(std::isfinite(fx_) && fx_ > 0.0 && std::isfinite(fy_) && fy_ > 0.0, c,
          "focal lengths must be positive and finite");
  require(std::isfinite(cx_) && std::isfinite(cy_), c, "principal point must be finite");
  for (const double k : c.distortion) require(std::isfinite(k), c, "distortion coefficients must be finite");
  switch (type_) {
    case CameraModelType::kPinhole: break;
    case CameraModelType::kPinholeRadtan: radtan_ = RadtanDistortion(c.distortion); break;
    case CameraModelType::kPinholeEquidistant: equidistant_ = EquidistantDistortion(c.distortion); break;
  }
}

bool CameraModel::is_valid_normalised(const Eigen::Vector2d& xy) const {
  switch (type_) {
    case CameraModelType::kPinhole: return xy.allFinite();
    case CameraModelType::kPinholeRadtan: return radtan_.is_valid(xy);
    case CameraModelType::kPinholeEquidistant: return equidistant_.is_valid(xy);
  }
  return false;
}

Eigen::Vector2d CameraModel::distort_normalised(const Eigen::Vector2d& xy, Eigen::Matrix2d* J_uv_xy) const {
  Eigen::Vector2d xd = xy;
  switch (type_) {
    case CameraModelType::kPinhole:
      if (J_uv_xy != nullptr) J_uv_xy->setIdentity();
      break;
    case CameraModelType::kPinholeRadtan: xd = radtan_.distort(xy, J_uv_xy); break;
    case CameraModelType::kPinholeEquidistant: xd = equidistant_.distort(xy, J_uv_xy); break;
  }
  if (J_uv_xy != nullptr) {
    J_uv_xy->row(0) *= fx_;
    J_uv_xy->row(1) *= fy_;
  }
  return {fx_ * xd.x() + cx_, fy_ * xd.y() + cy_};
}

bool CameraModel::project(const Eigen::Vector3d& p_c, Eigen::Vector2d& uv,
                          Eigen::Matrix<double, 2, 3>* J_uv_p) const {
  const double z = p_c.z();
  if (!(z >= kMinDepth)) return false;  // also rejects NaN
  const double inv_z = 1.0 / z;
  const Eigen::Vector2d xy{p_c.x() * inv_z, p_c.y() * inv_z};
  if (!is_valid_normalised(xy)) return false;
  if (J_uv_p == nullptr) {
    uv = distort_normalised(xy, nullptr);
    return true;
  }
  Eigen::Matrix2d J_uv_xy;
  uv = distort_normalised(xy, &J_uv_xy);
  // d xy / d p_c of the perspective division.
  Eigen::Matrix<double, 2, 3> J_xy_p;
  J_xy_p << inv_z, 0.0, -xy.x() * inv_z, 0.0, inv_z, -xy.y() * inv_z;
  *J_uv_p = J_uv_xy * J_xy_p;
  return true;
}

bool CameraModel::undistort_to_normalised(const Eigen::Vector2d& uv, Eigen::Vector2d& xy) const {
  const Eigen::Vector2d xd{(uv.x() - cx_) / fx_, (uv.y() - cy_) / fy_};
  switch (type_) {
    case CameraModelType::kPinhole: xy = xd; return xd.allFinite();
    case CameraModelType::kPinholeRadtan: return radtan_.undistort(xd, xy);
    case CameraModelType::kPinholeEquidistant: return equidistant_.undistort(xd, xy);
  }
  return false;
}

Eigen::Vector3d CameraModel::unproject(const Eigen::Vector2d& uv, bool* converged) const {
  Eigen::Vector2d xy;
  const bool ok = undistort_to_normalised(uv, xy);
  if (converged != nullptr) *converged = ok;
  return Eigen::Vector3d(xy.x(), xy.y(), 1.0).normalized();
}

}  // namespace vio::core
