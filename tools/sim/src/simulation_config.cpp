#include "vio/tools/sim/simulation_config.hpp"

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <Eigen/Geometry>
#include <yaml-cpp/yaml.h>

namespace vio::tools {
namespace {

Eigen::Isometry3d from_row_major(const double (&m)[12]) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) T.linear()(r, c) = m[r * 4 + c];
    T.translation()(r) = m[r * 4 + 3];
  }
  // The published matrices carry ~12 digits; re-orthonormalise so R^T R = I to double precision.
  T.linear() = Eigen::Quaterniond(T.linear()).normalized().toRotationMatrix();
  return T;
}

[[noreturn]] void bad(std::string_view file, const std::string& key, const std::string& expected) {
  throw std::invalid_argument(std::string(file) + ": '" + key + "': expected " + expected);
}

double get_double(const YAML::Node& n, std::string_view file, const std::string& key) {
  try {
    const double v = n.as<double>();
    if (!std::isfinite(v)) bad(file, key, "a finite number");
    return v;
  } catch (const YAML::Exception&) {
    bad(file, key, "a number");
  }
}

bool get_bool(const YAML::Node& n, std::string_view file, const std::string& key) {
  try {
    return n.as<bool>();
  } catch (const YAML::Exception&) {
    bad(file, key, "true or false");
  }
}

Eigen::Vector3d get_vec3(const YAML::Node& n, std::string_view file, const std::string& key) {
  if (!n.IsSequence() || n.size() != 3) bad(file, key, "a list of 3 numbers");
  return {get_double(n[0], file, key), get_double(n[1], file, key), get_double(n[2], file, key)};
}

}  // namespace

core::CameraCalibration euroc_cam0_calibration() {
  core::CameraCalibration c;
  c.name = "cam0";
  c.model = core::CameraModelType::kPinholeRadtan;
  c.width_px = 752;
  c.height_px = 480;
  c.fx_px = 458.654;
  c.fy_px = 457.296;
  c.cx_px = 367.215;
  c.cy_px = 248.375;
  c.distortion = {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05};
  const double T[12] = {0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975,
                        0.999557249008,  0.0149672133247, 0.025715529948,   -0.064676986768,
                        -0.0257744366974, 0.00375618835797, 0.999660727178, 0.00981073058949};
  c.T_i_c = from_row_major(T);
  c.rate_hz = 20.0;
  return c;
}

core::CameraCalibration euroc_cam1_calibration() {
  core::CameraCalibration c;
  c.name = "cam1";
  c.model = core::CameraModelType::kPinholeRadtan;
  c.width_px = 752;
  c.height_px = 480;
  c.fx_px = 457.587;
  c.fy_px = 456.134;
  c.cx_px = 379.999;
  c.cy_px = 255.238;
  c.distortion = {-0.28368365, 0.07451284, -0.00010473, -3.55590700e-05};
  const double T[12] = {0.0125552670891, -0.999755099723, 0.0182237714554, -0.0198435579556,
                        0.999598781151,  0.0130119051815, 0.0251588363115, 0.0453689425024,
                        -0.0253898008918, 0.0179005838253, 0.999517347078, 0.00786212447038};
  c.T_i_c = from_row_major(T);
  c.rate_hz = 20.0;
  return c;
}

SimulationConfig default_simulation_config() {
  SimulationConfig c;
  c.imu.gyro_noise_density = 1.6968e-04;
  c.imu.gyro_random_walk = 1.9393e-05;
  c.imu.accel_noise_density = 2.0e-3;
  c.imu.accel_random_walk = 3.0e-3;
  c.imu.rate_hz = 200.0;
  c.cameras = {euroc_cam0_calibration(), euroc_cam1_calibration()};
  return c;
}

void apply_config_text(std::string_view yaml_text, std::string_view file, SimulationConfig& c) {
  YAML::Node root;
  try {
    root = YAML::Load(std::string(yaml_text));
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument(std::string(file) + ": line " + std::to_string(e.mark.line + 1) + ": not valid YAML (" +
                                e.msg + ")");
  }
  if (root.IsNull()) return;
  if (!root.IsMap()) bad(file, "(top level)", "a map with sections imu, camera, spline, scene");
  for (const auto& section : root) {
    const std::string name = section.first.as<std::string>();
    const YAML::Node& body = section.second;
    if (!body.IsMap()) bad(file, name, "a map of settings");
    for (const auto& kv : body) {
      const std::string key = kv.first.as<std::string>();
      const std::string full = name + "." + key;
      const YAML::Node& v = kv.second;
      if (name == "imu") {
        if (key == "rate_hz") c.imu.rate_hz = get_double(v, file, full);
        else if (key == "gyroscope_noise_density") c.imu.gyro_noise_density = get_double(v, file, full);
        else if (key == "gyroscope_random_walk") c.imu.gyro_random_walk = get_double(v, file, full);
        else if (key == "accelerometer_noise_density") c.imu.accel_noise_density = get_double(v, file, full);
        else if (key == "accelerometer_random_walk") c.imu.accel_random_walk = get_double(v, file, full);
        else if (key == "initial_gyro_bias") c.initial_gyro_bias_rps = get_vec3(v, file, full);
        else if (key == "initial_accel_bias") c.initial_accel_bias_mps2 = get_vec3(v, file, full);
        else bad(file, full, "one of rate_hz, gyroscope_noise_density, gyroscope_random_walk, accelerometer_noise_density, "
                             "accelerometer_random_walk, initial_gyro_bias, initial_accel_bias");
      } else if (name == "camera") {
        if (key == "rate_hz") c.camera_rate_hz = get_double(v, file, full);
        else if (key == "exposure_ms") c.photometric.exposure_s = get_double(v, file, full) * 1e-3;
        else if (key == "stereo_baseline_m") {
          // cam1 = cam0 translated along cam0's x axis (a rectified rig of that baseline).
          const double b = get_double(v, file, full);
          if (!(b > 0.0)) bad(file, full, "a positive baseline in metres");
          core::CameraCalibration cam1 = c.cameras.at(0);
          cam1.name = "cam1";
          Eigen::Isometry3d T_c0_c1 = Eigen::Isometry3d::Identity();
          T_c0_c1.translation() = Eigen::Vector3d(b, 0.0, 0.0);
          cam1.T_i_c = c.cameras.at(0).T_i_c * T_c0_c1;
          c.cameras.at(1) = cam1;
        } else if (key == "motion_blur_max_subframes") {
          const double n = get_double(v, file, full);
          if (n < 1.0 || n > 64.0 || n != std::floor(n)) bad(file, full, "an integer in [1, 64] (1 = no motion blur)");
          c.photometric.blur_max_subframes = static_cast<int>(n);
        } else if (key == "vignetting") c.photometric.vignetting = get_double(v, file, full);
        else if (key == "read_noise_dn") c.photometric.read_noise_dn = get_double(v, file, full);
        else if (key == "shot_noise_gain") c.photometric.shot_noise_gain = get_double(v, file, full);
        else if (key == "illumination_amplitude") c.photometric.illumination_amplitude = get_double(v, file, full);
        else if (key == "noise") c.photometric.noise = get_bool(v, file, full);
        else bad(file, full, "one of rate_hz, exposure_ms, stereo_baseline_m, motion_blur_max_subframes, vignetting, "
                             "read_noise_dn, shot_noise_gain, illumination_amplitude, noise");
      } else if (name == "spline") {
        if (key == "knot_spacing_s") c.knot_spacing_s = get_double(v, file, full);
        else if (key == "smoothing_half_window_s") c.smoothing_half_window_s = get_double(v, file, full);
        else bad(file, full, "one of knot_spacing_s, smoothing_half_window_s");
      } else if (name == "scene") {
        if (!c.layout) c.layout = SceneLayout{};
        if (key == "indoor") c.layout->indoor = get_bool(v, file, full);
        else if (key == "wall_margin_m") c.layout->wall_margin_m = get_double(v, file, full);
        else if (key == "box_density_per_m2") c.layout->box_density_per_m2 = get_double(v, file, full);
        else if (key == "box_clearance_m") c.layout->box_clearance_m = get_double(v, file, full);
        else if (key == "texture_images") {
          if (!v.IsSequence()) bad(file, full, "a list of image file names");
          c.layout->texture_images.clear();
          for (const auto& item : v) {
            if (!item.IsScalar()) bad(file, full, "a list of image file names");
            c.layout->texture_images.push_back(item.as<std::string>());
          }
        } else bad(file, full, "one of indoor, wall_margin_m, box_density_per_m2, box_clearance_m, texture_images");
      } else {
        bad(file, name, "a section named imu, camera, spline or scene");
      }
    }
  }
}

void apply_config_file(const std::filesystem::path& file, SimulationConfig& config) {
  std::ifstream in(file);
  if (!in) throw std::invalid_argument(file.string() + ": cannot open the config file");
  std::stringstream ss;
  ss << in.rdbuf();
  apply_config_text(ss.str(), file.string(), config);
}

void validate(const SimulationConfig& c) {
  auto need = [](bool ok, const std::string& field, const std::string& expected) {
    if (!ok) throw std::invalid_argument("simulation config: '" + field + "': expected " + expected);
  };
  need(c.imu.rate_hz > 0.0 && c.imu.rate_hz <= 10000.0, "imu.rate_hz", "a rate in (0, 10000] Hz");
  need(c.imu.gyro_noise_density >= 0.0 && c.imu.gyro_random_walk >= 0.0 && c.imu.accel_noise_density >= 0.0 &&
           c.imu.accel_random_walk >= 0.0,
       "imu noise", "non-negative densities and random walks");
  need(c.camera_rate_hz > 0.0 && c.camera_rate_hz <= c.imu.rate_hz, "camera.rate_hz", "a rate in (0, imu.rate_hz] Hz");
  need(c.photometric.exposure_s >= 0.0 && c.photometric.exposure_s < 1.0 / c.camera_rate_hz, "camera.exposure_ms",
       "a non-negative exposure shorter than the frame period");
  need(c.photometric.vignetting >= 0.0 && c.photometric.vignetting <= 1.0, "camera.vignetting", "a value in [0, 1]");
  need(c.photometric.read_noise_dn >= 0.0 && c.photometric.shot_noise_gain >= 0.0, "camera noise", "non-negative values");
  need(c.knot_spacing_s >= 0.005 && c.knot_spacing_s <= 1.0, "spline.knot_spacing_s", "a spacing in [0.005, 1] s");
  need(c.smoothing_half_window_s >= 0.0 && c.smoothing_half_window_s <= 1.0, "spline.smoothing_half_window_s",
       "a half window in [0, 1] s");
  need(c.duration_s >= 0.0 && std::isfinite(c.duration_s), "duration", "a non-negative number of seconds");
  need(c.cameras.size() >= (c.stereo ? 2u : 1u), "cameras", "cam0 (and cam1 for stereo)");
  need(c.faults.jitter_ms * 1e-3 < 0.5 / c.camera_rate_hz, "faults.jitter_ms", "less than half the frame period");
}

}  // namespace vio::tools
