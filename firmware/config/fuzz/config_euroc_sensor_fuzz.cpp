// Fuzz entry for the EuRoC sensor.yaml readers (camera and IMU flavours of the same file format):
// parse or ConfigError, nothing else; parsed cameras must be accepted by the camera model.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "vio/core/camera/camera_model.hpp"
#include "vio/firmware/config_error.hpp"
#include "vio/firmware/euroc_sensor.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const vio::firmware::EurocCamera cam = vio::firmware::parse_euroc_camera(text, "fuzz-input", "cam0");
    const vio::core::CameraModel model(cam.calibration);
    bool converged = false;
    (void)model.unproject({model.cx(), model.cy()}, &converged);
    if (!converged) std::abort();
  } catch (const vio::firmware::ConfigError&) {
  }
  try {
    const vio::firmware::EurocImu imu = vio::firmware::parse_euroc_imu(text, "fuzz-input");
    if (!(imu.noise.rate_hz > 0.0)) std::abort();
  } catch (const vio::firmware::ConfigError&) {
  }
  return 0;
}
