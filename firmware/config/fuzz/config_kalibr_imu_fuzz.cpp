// Fuzz entry for the Kalibr imu.yaml reader: parse or ConfigError, nothing else.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "vio/firmware/config_error.hpp"
#include "vio/firmware/kalibr_imu.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const vio::firmware::KalibrImu imu = vio::firmware::parse_kalibr_imu(text, "fuzz-input");
    if (!(imu.noise.rate_hz > 0.0) || !(imu.noise.gyro_noise_density > 0.0)) std::abort();
  } catch (const vio::firmware::ConfigError&) {
  }
  return 0;
}
