#pragma once
// Reader for Kalibr's imu.yaml: the noise parameters accelerometer_noise_density,
// accelerometer_random_walk, gyroscope_noise_density, gyroscope_random_walk and update_rate, either at
// the top level (the input file of kalibr_calibrate_imu_camera) or under `imu0:` (the imu-camchain
// output form). rostopic is optional. Throws ConfigError on any problem.
#include <filesystem>
#include <string>
#include <string_view>

#include "vio/core/camera/imu_noise.hpp"

namespace vio::firmware {

struct KalibrImu {
  core::ImuNoise noise;
  std::string rostopic;  // empty when absent
};

KalibrImu parse_kalibr_imu(std::string_view yaml_text, const std::string& source_name);
KalibrImu load_kalibr_imu(const std::filesystem::path& file);

}  // namespace vio::firmware
