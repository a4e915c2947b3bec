#include "vio/core/camera/camera_calibration.hpp"

namespace vio::core {

std::string_view to_string(CameraModelType model) {
  switch (model) {
    case CameraModelType::kPinhole: return "pinhole";
    case CameraModelType::kPinholeRadtan: return "pinhole-radtan";
    case CameraModelType::kPinholeEquidistant: return "pinhole-equidistant";
  }
  return "unknown";
}

}  // namespace vio::core
