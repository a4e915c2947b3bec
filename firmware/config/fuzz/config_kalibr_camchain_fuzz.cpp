// Fuzz entry for the Kalibr camchain reader: any input must either parse into calibrations the
// camera model accepts, or raise ConfigError. Anything else (another exception, a crash, a sanitizer
// report) is a bug.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "vio/core/camera/camera_model.hpp"
#include "vio/firmware/config_error.hpp"
#include "vio/firmware/kalibr_camchain.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const vio::firmware::KalibrCamchain chain = vio::firmware::parse_kalibr_camchain(text, "fuzz-input");
    if (chain.cameras.empty()) std::abort();  // the reader promises at least one camera
    for (const auto& cam : chain.cameras) {
      const vio::core::CameraModel model(cam.calibration);  // validated input must be usable
      bool converged = false;
      (void)model.unproject({model.cx(), model.cy()}, &converged);
      if (!converged) std::abort();  // the principal point always undistorts (x = 0)
    }
  } catch (const vio::firmware::ConfigError&) {
  }
  return 0;
}
