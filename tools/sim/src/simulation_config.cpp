#include "vio/tools/sim/simulation_config.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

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

// One key of a config section and how its YAML value is applied (`full` is "section.key").
struct Setting {
  std::string_view key;
  std::function<void(const YAML::Node&, const std::string& full)> apply;
};

void apply_section(const YAML::Node& body, std::string_view file, const std::string& section,
                   const std::vector<Setting>& settings) {
  for (const auto& kv : body) {
    const std::string key = kv.first.as<std::string>();
    const std::string full = section + "." + key;
    const auto it = std::find_if(settings.begin(), settings.end(), [&](const Setting& s) { return s.key == key; });
    if (it == settings.end()) {
      std::string keys;
      for (const Setting& s : settings) keys += (keys.empty() ? "" : ", ") + std::string(s.key);
      bad(file, full, "one of " + keys);
    }
    it->apply(kv.second, full);
  }
}

}  // namespace

namespace {

// An EuRoC VI-sensor camera (MT9M034, 752x480, 20 Hz, radtan) from its Kalibr intrinsics [px],
// distortion and row-major T_BS (body <- camera).
core::CameraCalibration euroc_camera(const char* name, const double (&fx_fy_cx_cy)[4], const double (&radtan)[4],
                                     const double (&T_B_S)[12]) {
  core::CameraCalibration c;
  c.name = name;
  c.model = core::CameraModelType::kPinholeRadtan;
  c.width_px = 752;
  c.height_px = 480;
  c.fx_px = fx_fy_cx_cy[0];
  c.fy_px = fx_fy_cx_cy[1];
  c.cx_px = fx_fy_cx_cy[2];
  c.cy_px = fx_fy_cx_cy[3];
  c.distortion = {radtan[0], radtan[1], radtan[2], radtan[3]};
  c.T_i_c = from_row_major(T_B_S);
  c.rate_hz = 20.0;
  return c;
}

}  // namespace

// EuRoC mav0/cam0/sensor.yaml and mav0/cam1/sensor.yaml (Burri et al., IJRR 2016).
core::CameraCalibration euroc_cam0_calibration() {
  const double T[12] = {0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975,
                        0.999557249008,  0.0149672133247, 0.025715529948,   -0.064676986768,
                        -0.0257744366974, 0.00375618835797, 0.999660727178, 0.00981073058949};
  return euroc_camera("cam0", {458.654, 457.296, 367.215, 248.375}, {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05},
                      T);
}

core::CameraCalibration euroc_cam1_calibration() {
  const double T[12] = {0.0125552670891, -0.999755099723, 0.0182237714554, -0.0198435579556,
                        0.999598781151,  0.0130119051815, 0.0251588363115, 0.0453689425024,
                        -0.0253898008918, 0.0179005838253, 0.999517347078, 0.00786212447038};
  return euroc_camera("cam1", {457.587, 456.134, 379.999, 255.238}, {-0.28368365, 0.07451284, -0.00010473, -3.55590700e-05},
                      T);
}

core::CameraCalibration downscaled_camera(const core::CameraCalibration& full, int factor) {
  if (factor < 1) throw std::invalid_argument("downscaled_camera: factor " + std::to_string(factor) + "; expected >= 1");
  const double f = static_cast<double>(factor);
  core::CameraCalibration c = full;
  c.width_px = full.width_px / factor;
  c.height_px = full.height_px / factor;
  c.fx_px /= f;
  c.fy_px /= f;
  c.cx_px = (c.cx_px + 0.5) / f - 0.5;
  c.cy_px = (c.cy_px + 0.5) / f - 0.5;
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

  // Key tables: the documented keys (simulation_config.hpp) and what each sets; an unknown key's error
  // lists the section's keys from the same table.
  const auto number = [file](std::string_view key, double& dst, double scale = 1.0) {
    return Setting{key, [file, &dst, scale](const YAML::Node& v, const std::string& full) {
                     dst = get_double(v, file, full) * scale;
                   }};
  };
  const auto flag = [file](std::string_view key, bool& dst) {
    return Setting{key, [file, &dst](const YAML::Node& v, const std::string& full) { dst = get_bool(v, file, full); }};
  };
  const auto vec3 = [file](std::string_view key, Eigen::Vector3d& dst) {
    return Setting{key, [file, &dst](const YAML::Node& v, const std::string& full) { dst = get_vec3(v, file, full); }};
  };
  const auto custom = [](std::string_view key, std::function<void(const YAML::Node&, const std::string&)> apply) {
    return Setting{key, std::move(apply)};
  };
  const std::vector<Setting> imu = {
      number("rate_hz", c.imu.rate_hz),
      number("gyroscope_noise_density", c.imu.gyro_noise_density),
      number("gyroscope_random_walk", c.imu.gyro_random_walk),
      number("accelerometer_noise_density", c.imu.accel_noise_density),
      number("accelerometer_random_walk", c.imu.accel_random_walk),
      vec3("initial_gyro_bias", c.initial_gyro_bias_rps),
      vec3("initial_accel_bias", c.initial_accel_bias_mps2)};
  const std::vector<Setting> camera = {
      number("rate_hz", c.camera_rate_hz),
      number("exposure_ms", c.photometric.exposure_s, 1e-3),
      custom("stereo_baseline_m",
             [&c, file](const YAML::Node& v, const std::string& full) {
               // cam1 = cam0 translated along cam0's x axis (a rectified rig of that baseline).
               const double b = get_double(v, file, full);
               if (!(b > 0.0)) bad(file, full, "a positive baseline in metres");
               core::CameraCalibration cam1 = c.cameras.at(0);
               cam1.name = "cam1";
               Eigen::Isometry3d T_c0_c1 = Eigen::Isometry3d::Identity();
               T_c0_c1.translation() = Eigen::Vector3d(b, 0.0, 0.0);
               cam1.T_i_c = c.cameras.at(0).T_i_c * T_c0_c1;
               c.cameras.at(1) = cam1;
             }),
      custom("motion_blur_max_subframes",
             [&c, file](const YAML::Node& v, const std::string& full) {
               const double n = get_double(v, file, full);
               if (n < 1.0 || n > 64.0 || n != std::floor(n)) bad(file, full, "an integer in [1, 64] (1 = no motion blur)");
               c.photometric.blur_max_subframes = static_cast<int>(n);
             }),
      number("vignetting", c.photometric.vignetting),
      number("read_noise_dn", c.photometric.read_noise_dn),
      number("shot_noise_gain", c.photometric.shot_noise_gain),
      number("illumination_amplitude", c.photometric.illumination_amplitude),
      flag("noise", c.photometric.noise)};
  const std::vector<Setting> spline = {number("knot_spacing_s", c.knot_spacing_s),
                                       number("smoothing_half_window_s", c.smoothing_half_window_s)};

  for (const auto& section : root) {
    const std::string name = section.first.as<std::string>();
    const YAML::Node& body = section.second;
    if (!body.IsMap()) bad(file, name, "a map of settings");
    if (name == "imu") {
      apply_section(body, file, name, imu);
    } else if (name == "camera") {
      apply_section(body, file, name, camera);
    } else if (name == "spline") {
      apply_section(body, file, name, spline);
    } else if (name == "scene") {
      if (body.size() == 0) continue;
      if (!c.layout) c.layout = SceneLayout{};
      SceneLayout& l = *c.layout;
      const std::vector<Setting> scene = {
          flag("indoor", l.indoor),
          number("wall_margin_m", l.wall_margin_m),
          number("box_density_per_m2", l.box_density_per_m2),
          number("box_clearance_m", l.box_clearance_m),
          custom("texture_images", [&l, file](const YAML::Node& v, const std::string& full) {
            if (!v.IsSequence()) bad(file, full, "a list of image file names");
            l.texture_images.clear();
            for (const auto& item : v) {
              if (!item.IsScalar()) bad(file, full, "a list of image file names");
              l.texture_images.push_back(item.as<std::string>());
            }
          })};
      apply_section(body, file, name, scene);
    } else {
      bad(file, name, "a section named imu, camera, spline or scene");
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
