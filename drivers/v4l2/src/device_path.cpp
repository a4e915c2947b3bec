#include "vio/drivers/v4l2/device_path.hpp"

#include <stdexcept>

namespace vio::drivers {

std::string resolve_v4l2_device_path(const std::string& name) {
  if (name.empty() || name == "." || name == "..") {
    throw std::invalid_argument("V4L2 device name '" + name +
                                "' is not a path or a /dev/v4l/by-id name");
  }
  if (name.find('/') != std::string::npos) {
    return name;
  }
  if (name.size() > 5 && name.compare(0, 5, "video") == 0 &&
      name.find_first_not_of("0123456789", 5) == std::string::npos) {
    return "/dev/" + name;
  }
  return "/dev/v4l/by-id/" + name;
}

}  // namespace vio::drivers
