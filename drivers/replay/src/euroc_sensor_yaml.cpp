#include "vio/drivers/replay/euroc_sensor_yaml.hpp"

#include <yaml-cpp/yaml.h>

#include <charconv>
#include <cmath>
#include <string>

#include "vio/drivers/replay/euroc_format_error.hpp"

namespace vio::drivers {
namespace {

// A sensor.yaml is a few hundred bytes; refusing huge inputs bounds parse time and memory.
constexpr std::size_t kMaxYamlBytes = 1U << 20U;
// Largest image side we accept; far above any camera, small enough that W*H cannot overflow int.
constexpr int kMaxSidePx = 1 << 15;

std::string prefix(std::string_view file) { return "'" + std::string(file) + "': "; }

std::string yaml_error(std::string_view file, const YAML::Exception& e) {
  std::string out = prefix(file);
  if (!e.mark.is_null()) out += "line " + std::to_string(e.mark.line + 1) + ": ";
  return out + "not valid YAML (" + e.msg + ")";
}

YAML::Node load(std::string_view text, std::string_view file) {
  if (text.size() > kMaxYamlBytes) {
    throw EurocFormatError(prefix(file) + "file is " + std::to_string(text.size()) +
                           " bytes; expected a sensor.yaml of at most " + std::to_string(kMaxYamlBytes));
  }
  YAML::Node root;
  try {
    root = YAML::Load(std::string(text));
  } catch (const YAML::Exception& e) {
    throw EurocFormatError(yaml_error(file, e));
  }
  if (!root.IsMap()) throw EurocFormatError(prefix(file) + "expected a YAML mapping of sensor fields at top level");
  return root;
}

double positive_number(const YAML::Node& root, const char* key, std::string_view file, std::string_view expected) {
  const YAML::Node n = root[key];
  if (!n) throw EurocFormatError(prefix(file) + "field '" + key + "' is missing; expected " + std::string(expected));
  double v = 0.0;
  bool ok = n.IsScalar();
  if (ok) {
    const std::string& s = n.Scalar();
    const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    ok = ec == std::errc() && ptr == s.data() + s.size() && std::isfinite(v) && v > 0.0;
  }
  if (!ok) {
    throw EurocFormatError(prefix(file) + "field '" + key + "' is not valid; expected " + std::string(expected));
  }
  return v;
}

void check_sensor_type(const YAML::Node& root, std::string_view file, std::string_view wanted) {
  const YAML::Node n = root["sensor_type"];
  if (n && (!n.IsScalar() || n.Scalar() != wanted)) {
    throw EurocFormatError(prefix(file) + "field 'sensor_type' is '" + (n.IsScalar() ? n.Scalar() : "<not a scalar>") +
                           "'; expected '" + std::string(wanted) + "'");
  }
}

std::string number(double v) {
  std::array<char, 32> buf{};
  const auto [ptr, ec] = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  (void)ec;
  std::string s(buf.data(), ptr);
  // Keep integers recognisable as floating point for readers that care (OpenCV FileStorage).
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

std::string matrix_block(const std::array<double, 16>& m) {
  std::string out = "T_BS:\n  cols: 4\n  rows: 4\n  data: [";
  for (std::size_t i = 0; i < 16; ++i) {
    if (i > 0) out += (i % 4 == 0) ? ",\n         " : ", ";
    out += number(m[i]);
  }
  return out + "]\n";
}

// A double-quoted YAML scalar: any text (colons, '#', newlines) stays one safe value.
std::string yaml_quoted(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (c == '\n' || c == '\r' || c == '\t') {
      out += ' ';
    } else {
      out += c;
    }
  }
  return out + "\"";
}

}  // namespace

namespace {

EurocCameraInfo camera_info(std::string_view text, std::string_view file_name) {
  const YAML::Node root = load(text, file_name);
  check_sensor_type(root, file_name, "camera");
  EurocCameraInfo info;
  const YAML::Node res = root["resolution"];
  constexpr const char* kResolution = "a list of 2 positive integers [width, height] in pixels";
  if (!res) throw EurocFormatError(prefix(file_name) + "field 'resolution' is missing; expected " + kResolution);
  bool ok = res.IsSequence() && res.size() == 2 && res[0].IsScalar() && res[1].IsScalar();
  if (ok) {
    for (std::size_t k = 0; k < 2; ++k) {
      const std::string& s = res[k].Scalar();
      int v = 0;
      const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
      ok = ok && ec == std::errc() && ptr == s.data() + s.size() && v > 0 && v <= kMaxSidePx;
      (k == 0 ? info.width_px : info.height_px) = v;
    }
  }
  if (!ok) {
    throw EurocFormatError(prefix(file_name) + "field 'resolution' is not valid; expected " + kResolution +
                           " (each at most " + std::to_string(kMaxSidePx) + ")");
  }
  info.rate_hz = positive_number(root, "rate_hz", file_name, "a positive frame rate in Hz");
  return info;
}

EurocImuInfo imu_info(std::string_view text, std::string_view file_name) {
  const YAML::Node root = load(text, file_name);
  check_sensor_type(root, file_name, "imu");
  EurocImuInfo info;
  info.rate_hz = positive_number(root, "rate_hz", file_name, "a positive sample rate in Hz");
  return info;
}

// yaml-cpp can also throw while looking fields up (e.g. a map with non-scalar keys).
template <typename Fn>
auto translating_yaml_errors(std::string_view file_name, Fn fn) {
  try {
    return fn();
  } catch (const YAML::Exception& e) {
    throw EurocFormatError(yaml_error(file_name, e));
  }
}

}  // namespace

EurocCameraInfo parse_euroc_camera_yaml(std::string_view text, std::string_view file_name) {
  return translating_yaml_errors(file_name, [&] { return camera_info(text, file_name); });
}

EurocImuInfo parse_euroc_imu_yaml(std::string_view text, std::string_view file_name) {
  return translating_yaml_errors(file_name, [&] { return imu_info(text, file_name); });
}

std::string format_euroc_camera_yaml(const EurocCameraYaml& y) {
  std::string out = "%YAML:1.0\n# General sensor definitions.\nsensor_type: camera\ncomment: " + yaml_quoted(y.comment) +
                    "\n\n# Sensor extrinsics wrt. the body-frame.\n" + matrix_block(y.T_B_S) +
                    "\n# Camera specific definitions.\nrate_hz: " + number(y.info.rate_hz) + "\nresolution: [" +
                    std::to_string(y.info.width_px) + ", " + std::to_string(y.info.height_px) +
                    "]\ncamera_model: " + yaml_quoted(y.camera_model) + "\nintrinsics: [";
  for (std::size_t i = 0; i < 4; ++i) out += (i ? ", " : "") + number(y.intrinsics[i]);
  out += "] #fu, fv, cu, cv\ndistortion_model: " + yaml_quoted(y.distortion_model) + "\ndistortion_coefficients: [";
  for (std::size_t i = 0; i < y.distortion_coefficients.size(); ++i) {
    out += (i ? ", " : "") + number(y.distortion_coefficients[i]);
  }
  return out + "]\n";
}

std::string format_euroc_imu_yaml(const EurocImuYaml& y) {
  return "%YAML:1.0\nsensor_type: imu\ncomment: " + yaml_quoted(y.comment) +
         "\n\n# Sensor extrinsics wrt. the body-frame.\n" + matrix_block(y.T_B_S) + "rate_hz: " + number(y.info.rate_hz) +
         "\n\n# inertial sensor noise model parameters (static)\ngyroscope_noise_density: " +
         number(y.gyroscope_noise_density) + "     # [ rad / s / sqrt(Hz) ]\ngyroscope_random_walk: " +
         number(y.gyroscope_random_walk) + "       # [ rad / s^2 / sqrt(Hz) ]\naccelerometer_noise_density: " +
         number(y.accelerometer_noise_density) + "  # [ m / s^2 / sqrt(Hz) ]\naccelerometer_random_walk: " +
         number(y.accelerometer_random_walk) + "    # [ m / s^3 / sqrt(Hz) ]\n";
}

std::string format_euroc_groundtruth_yaml() {
  return "%YAML:1.0\nsensor_type: visual-inertial\ncomment: ground truth written by vio-firmware\n\n" +
         matrix_block({1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1});
}

}  // namespace vio::drivers
