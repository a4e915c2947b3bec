// Fuzz target: the sensor.yaml reader (camera and IMU). The first byte picks which; the rest is the
// file text. Bad input must end in an EurocFormatError (never a crash, hang or other exception), and
// an accepted file must have yielded sane values.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "vio/drivers/replay/euroc_format_error.hpp"
#include "vio/drivers/replay/euroc_sensor_yaml.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace vio::drivers;
  if (size == 0) return 0;
  const std::string_view text(reinterpret_cast<const char*>(data + 1), size - 1);
  try {
    if ((data[0] & 1U) == 0) {
      const EurocCameraInfo info = parse_euroc_camera_yaml(text, "cam0/sensor.yaml");
      if (info.width_px <= 0 || info.height_px <= 0 || !(info.rate_hz > 0.0) || !std::isfinite(info.rate_hz)) {
        std::abort();
      }
    } else {
      const EurocImuInfo info = parse_euroc_imu_yaml(text, "imu0/sensor.yaml");
      if (!(info.rate_hz > 0.0) || !std::isfinite(info.rate_hz)) std::abort();
    }
  } catch (const EurocFormatError& e) {
    if (std::string_view(e.what()).find("sensor.yaml") == std::string_view::npos) std::abort();
  }
  return 0;
}
