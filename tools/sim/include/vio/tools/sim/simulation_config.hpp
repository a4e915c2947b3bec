#pragma once
// Everything a simulation run depends on. Defaults reproduce the EuRoC VI-sensor (Burri et al.,
// IJRR 2016): cam0/cam1 MT9M034 752x480 at 20 Hz with their Kalibr intrinsics, radtan distortion and
// T_BS, and the ADIS16448 IMU at 200 Hz with the noise densities of EuRoC's imu0/sensor.yaml.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "vio/core/camera/camera_calibration.hpp"
#include "vio/core/camera/imu_noise.hpp"
#include "vio/tools/sim/camera_renderer.hpp"
#include "vio/tools/sim/fault_spec.hpp"
#include "vio/tools/sim/scene.hpp"

namespace vio::tools {

struct SimulationConfig {
  std::optional<std::filesystem::path> trajectory;  // TUM or EuRoC csv; else `profile`
  std::string profile = "corridor";
  double duration_s = 0.0;  // 0: the whole trajectory file, or 60 s of a profile
  uint64_t seed = 1;
  bool stereo = false;

  double knot_spacing_s = 0.05;           // spline control points
  double smoothing_half_window_s = 0.025;  // pose averaging before the fit (trajectory files)

  core::ImuNoise imu{};  // set to EuRoC's ADIS16448 by default_simulation_config()
  Eigen::Vector3d initial_gyro_bias_rps = Eigen::Vector3d::Zero();
  Eigen::Vector3d initial_accel_bias_mps2 = Eigen::Vector3d::Zero();

  std::vector<core::CameraCalibration> cameras;  // cam0, cam1 (cam1 used with stereo)
  double camera_rate_hz = 20.0;
  PhotometricModel photometric;

  std::optional<SceneLayout> layout;  // overrides the profile's / the default room
  FaultSpec faults;
};

SimulationConfig default_simulation_config();
core::CameraCalibration euroc_cam0_calibration();
core::CameraCalibration euroc_cam1_calibration();
// `full` at 1/factor of its resolution, the same lens: focal lengths / factor, pixel centres kept
// (c' = (c + 0.5) / factor - 0.5). Fast fault and dataset tests render e.g. EuRoC's 752x480 at 188x120.
// Throws std::invalid_argument for factor < 1.
core::CameraCalibration downscaled_camera(const core::CameraCalibration& full, int factor);

// Applies a YAML config file on top of `config`. Accepted keys (all optional):
//   imu:    rate_hz, gyroscope_noise_density, gyroscope_random_walk, accelerometer_noise_density,
//           accelerometer_random_walk, initial_gyro_bias [3], initial_accel_bias [3]
//   camera: rate_hz, exposure_ms, stereo_baseline_m, motion_blur_max_subframes, vignetting,
//           read_noise_dn, shot_noise_gain, illumination_amplitude, noise (bool)
//   spline: knot_spacing_s, smoothing_half_window_s
//   scene:  indoor (bool), wall_margin_m, box_density_per_m2, box_clearance_m, texture_images (list of
//           image files used as the first textures; the rest stay procedural)
// Throws std::invalid_argument naming the file, the key and what was expected.
void apply_config_file(const std::filesystem::path& file, SimulationConfig& config);
void apply_config_text(std::string_view yaml_text, std::string_view file_name, SimulationConfig& config);

// Checks ranges (rates > 0, densities >= 0, ...); throws std::invalid_argument naming the field.
void validate(const SimulationConfig& config);

}  // namespace vio::tools
