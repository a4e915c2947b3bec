#include "vio/firmware/firmware_config.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <set>
#include <type_traits>
#include <utility>

#include "kalibr_nodes.hpp"
#include "yaml_reader.hpp"

namespace vio::firmware {
namespace {

using detail::join_key;
using detail::YamlReader;

// ---- rendering -----------------------------------------------------------------------------------

std::string render_number(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest text that reads back exactly
  std::string s(buf, r.ptr);
  if (s.find_first_of(".en") == std::string::npos) s += ".0";  // stays a float for the reader's eye
  return s;
}

std::string render_text(const std::string& s) {
  std::string out = "\"";
  for (const char ch : s) {
    const auto u = static_cast<unsigned char>(ch);
    if (ch == '"' || ch == '\\') {
      out += '\\';
      out += ch;
    } else if (u < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", static_cast<unsigned>(u));
      out += buf;
    } else {
      out += ch;
    }
  }
  return out + "\"";
}

std::string render_bounds(double lo, bool lo_open, double hi) {
  return std::string(lo_open ? "(" : "[") + render_number(lo) + ", " + render_number(hi) + "]";
}

// ---- the key table -------------------------------------------------------------------------------

struct Context {
  std::filesystem::path base_dir;
};

struct Field {
  std::string path;
  std::string type;  // as docs/config.md spells it
  std::vector<std::string> choices;
  std::function<void(FirmwareConfig&, const YamlReader&, const YAML::Node&, const Context&)> read;
  // YAML text of the value; a text containing '\n' is a block mapping printed under the key.
  std::function<std::string(const FirmwareConfig&)> print;
};

template <class Acc>
using Member = std::remove_reference_t<std::invoke_result_t<Acc, FirmwareConfig&>>;

// The value of acc on a const configuration (acc is written for the mutable one).
template <class Acc>
Member<Acc> get(const FirmwareConfig& c, Acc acc) {
  return acc(const_cast<FirmwareConfig&>(c));  // NOLINT: acc only selects a member; nothing is written
}

template <class Acc>
Field boolean(std::string path, Acc acc) {
  Field f;
  f.type = "bool";
  f.read = [path, acc](FirmwareConfig& c, const YamlReader& rd, const YAML::Node& n, const Context&) {
    if (!n.IsScalar() || (n.Scalar() != "true" && n.Scalar() != "false")) {
      rd.fail(path, n, "expected true or false, got " + (n.IsScalar() ? "'" + n.Scalar().substr(0, 40) + "'" : std::string("no scalar")));
    }
    acc(c) = n.Scalar() == "true";
  };
  f.print = [acc](const FirmwareConfig& c) { return std::string(get(c, acc) ? "true" : "false"); };
  f.path = std::move(path);
  return f;
}

// Whole numbers: decimal with an optional sign, or 0x hexadecimal; nothing else (no 1.0, no 1e3).
bool parse_integer(const std::string& s, long long& out) {
  if (s.empty()) return false;
  std::size_t i = 0;
  bool negative = false;
  if (s[0] == '-' || s[0] == '+') {
    negative = s[0] == '-';
    i = 1;
  }
  int base = 10;
  if (s.size() > i + 2 && s[i] == '0' && (s[i + 1] == 'x' || s[i + 1] == 'X')) {
    base = 16;
    i += 2;
  }
  if (i >= s.size()) return false;
  unsigned long long v = 0;
  const auto r = std::from_chars(s.data() + i, s.data() + s.size(), v, base);
  if (r.ec != std::errc() || r.ptr != s.data() + s.size()) return false;
  if (v > static_cast<unsigned long long>(std::numeric_limits<long long>::max())) return false;
  out = negative ? -static_cast<long long>(v) : static_cast<long long>(v);
  return true;
}

template <class Acc>
Field integer(std::string path, long long lo, long long hi, Acc acc, bool hex = false) {
  using T = Member<Acc>;
  static_assert(std::is_integral_v<T>);
  Field f;
  f.type = "int";
  f.read = [path, lo, hi, acc, hex](FirmwareConfig& c, const YamlReader& rd, const YAML::Node& n, const Context&) {
    const auto show = [hex](long long v) {
      if (!hex) return std::to_string(v);
      char buf[32];
      std::snprintf(buf, sizeof buf, "0x%llX", static_cast<unsigned long long>(v));
      return std::string(buf);
    };
    const std::string expected = "expected a whole number in [" + show(lo) + ", " + show(hi) + "]";
    long long v = 0;
    if (!n.IsScalar() || !parse_integer(n.Scalar(), v)) {
      rd.fail(path, n, expected + ", got " + (n.IsScalar() ? "'" + n.Scalar().substr(0, 40) + "'" : std::string("no scalar")));
    }
    if (v < lo || v > hi) rd.fail(path, n, expected + ", got " + n.Scalar());
    acc(c) = static_cast<T>(v);
  };
  f.print = [acc, hex](const FirmwareConfig& c) {
    const auto v = static_cast<long long>(get(c, acc));
    if (!hex) return std::to_string(v);
    char buf[32];
    std::snprintf(buf, sizeof buf, "0x%llX", static_cast<unsigned long long>(v));
    return std::string(buf);
  };
  f.path = std::move(path);
  return f;
}

template <class Acc>
Field number(std::string path, double lo, bool lo_open, double hi, Acc acc) {
  Field f;
  f.type = "float";
  f.read = [path, lo, lo_open, hi, acc](FirmwareConfig& c, const YamlReader& rd, const YAML::Node& n, const Context&) {
    const double v = rd.number(n, path);
    if (v < lo || (lo_open && v == lo) || v > hi) {
      rd.fail(path, n, "expected a number in " + render_bounds(lo, lo_open, hi) + ", got " + n.Scalar());
    }
    acc(c) = v;
  };
  f.print = [acc](const FirmwareConfig& c) { return render_number(get(c, acc)); };
  f.path = std::move(path);
  return f;
}

// A 3-vector [x, y, z]; unit: its norm must be 1 (within 1e-3), for a direction.
template <class Acc>
Field vector3(std::string path, bool unit, Acc acc) {
  Field f;
  f.type = unit ? "unit 3-vector" : "3-vector";
  f.read = [path, unit, acc](FirmwareConfig& c, const YamlReader& rd, const YAML::Node& n, const Context&) {
    const std::vector<double> v = rd.numbers(n, path, 3, "[x, y, z]");
    const Eigen::Vector3d x(v[0], v[1], v[2]);
    if (unit && std::abs(x.norm() - 1.0) > 1e-3) {
      rd.fail(path, n, "expected a unit vector (a direction), got norm " + render_number(x.norm()));
    }
    acc(c) = x;
  };
  f.print = [acc](const FirmwareConfig& c) {
    const Eigen::Vector3d x = get(c, acc);
    return "[" + render_number(x.x()) + ", " + render_number(x.y()) + ", " + render_number(x.z()) + "]";
  };
  f.path = std::move(path);
  return f;
}

template <class Acc>
Field text(std::string path, std::size_t max_length, bool may_be_empty, Acc acc) {
  Field f;
  f.type = "string";
  f.read = [path, max_length, may_be_empty, acc](FirmwareConfig& c, const YamlReader& rd, const YAML::Node& n,
                                                 const Context&) {
    const std::string s = rd.string(n, path);
    if (s.empty() && !may_be_empty) rd.fail(path, n, "expected a non-empty text");
    if (s.size() > max_length) {
      rd.fail(path, n, "expected at most " + std::to_string(max_length) + " characters, got " + std::to_string(s.size()));
    }
    acc(c) = s;
  };
  f.print = [acc](const FirmwareConfig& c) { return render_text(get(c, acc)); };
  f.path = std::move(path);
  return f;
}

template <class E>
using Choices = std::vector<std::pair<std::string, E>>;

template <class E>
std::string choice_list(const Choices<E>& choices) {
  std::string s;
  for (const auto& [name, value] : choices) s += (s.empty() ? "" : ", ") + name;
  return s;
}

template <class Acc>
Field choice(std::string path, Choices<Member<Acc>> choices, Acc acc) {
  Field f;
  f.type = "enum";
  for (const auto& ch : choices) f.choices.push_back(ch.first);
  f.read = [path, choices, acc](FirmwareConfig& c, const YamlReader& rd, const YAML::Node& n, const Context&) {
    const std::string s = rd.string(n, path);
    for (const auto& [name, value] : choices) {
      if (s == name) {
        acc(c) = value;
        return;
      }
    }
    rd.fail(path, n, "expected one of " + choice_list(choices) + ", got '" + s.substr(0, 40) + "'");
  };
  f.print = [choices, acc](const FirmwareConfig& c) {
    for (const auto& [name, value] : choices) {
      if (value == get(c, acc)) return name;
    }
    return std::string("?");
  };
  f.path = std::move(path);
  return f;
}

constexpr const char* kAxisNames[] = {"x", "y", "z"};

Field axis_map(std::string path) {
  Field f;
  f.type = "axes";
  f.read = [path](FirmwareConfig& c, const YamlReader& rd, const YAML::Node& n, const Context&) {
    const std::string expected =
        "expected a list of 3 sensor axes for body x, y, z, each x, y or z with an optional '-', e.g. [x, -y, -z]";
    if (!n.IsSequence() || n.size() != 3) rd.fail(path, n, expected);
    std::array<int, 3> m{};
    for (std::size_t k = 0; k < 3; ++k) {
      const std::string item_path = detail::join_index(path, k);
      const std::string s = n[k].IsScalar() ? n[k].Scalar() : std::string();
      const bool neg = !s.empty() && s[0] == '-';
      const std::string axis = neg || (!s.empty() && s[0] == '+') ? s.substr(1) : s;
      int index = 0;
      for (int a = 0; a < 3; ++a) {
        if (axis == kAxisNames[a]) index = a + 1;
      }
      if (index == 0) rd.fail(item_path, n[k], expected + ", got " + (s.empty() ? std::string("no axis") : "'" + s.substr(0, 20) + "'"));
      m[k] = neg ? -index : index;
    }
    // Each sensor axis once, and det +1 (a mirror image is no mounting).
    double R[3][3] = {};
    for (std::size_t k = 0; k < 3; ++k) {
      R[k][static_cast<std::size_t>(std::abs(m[k]) - 1)] = m[k] > 0 ? 1.0 : -1.0;
    }
    if (std::abs(m[0]) == std::abs(m[1]) || std::abs(m[0]) == std::abs(m[2]) || std::abs(m[1]) == std::abs(m[2])) {
      rd.fail(path, n, "each sensor axis must appear once; " + expected);
    }
    const double det = R[0][0] * (R[1][1] * R[2][2] - R[1][2] * R[2][1]) -
                       R[0][1] * (R[1][0] * R[2][2] - R[1][2] * R[2][0]) +
                       R[0][2] * (R[1][0] * R[2][1] - R[1][1] * R[2][0]);
    if (det < 0.0) {
      rd.fail(path, n, "is a reflection (determinant -1), expected a rotation: flip the sign of one more axis");
    }
    c.sensors.imu.axis_map = m;
  };
  f.print = [](const FirmwareConfig& c) {
    std::string s = "[";
    for (std::size_t k = 0; k < 3; ++k) {
      const int v = c.sensors.imu.axis_map[k];
      s += (k == 0 ? "" : ", ") + std::string(v < 0 ? "-" : "") + kAxisNames[std::abs(v) - 1];
    }
    return s + "]";
  };
  f.path = std::move(path);
  return f;
}

// ---- inline calibration printing (Kalibr layout, so the reader takes it back) ----------------------

std::string matrix_rows(const Eigen::Matrix4d& T, const std::string& indent) {
  std::string s;
  for (Eigen::Index r = 0; r < 4; ++r) {
    s += "\n" + indent + "- [";
    for (Eigen::Index col = 0; col < 4; ++col) s += (col == 0 ? "" : ", ") + render_number(T(r, col));
    s += "]";
  }
  return s;
}

std::string print_camchain(const KalibrCamchain& chain) {
  std::string s;
  for (const KalibrCamera& cam : chain.cameras) {
    const core::CameraCalibration& c = cam.calibration;
    s += "\n" + c.name + ":";
    s += "\n  camera_model: pinhole";
    s += "\n  intrinsics: [" + render_number(c.fx_px) + ", " + render_number(c.fy_px) + ", " + render_number(c.cx_px) +
         ", " + render_number(c.cy_px) + "]";
    const char* model = c.model == core::CameraModelType::kPinholeRadtan       ? "radtan"
                        : c.model == core::CameraModelType::kPinholeEquidistant ? "equidistant"
                                                                                : "none";
    s += std::string("\n  distortion_model: ") + model;
    s += "\n  distortion_coeffs: [";
    if (c.model != core::CameraModelType::kPinhole) {
      for (std::size_t k = 0; k < c.distortion.size(); ++k) s += (k == 0 ? "" : ", ") + render_number(c.distortion[k]);
    }
    s += "]";
    s += "\n  resolution: [" + std::to_string(c.width_px) + ", " + std::to_string(c.height_px) + "]";
    s += "\n  T_cam_imu:" + matrix_rows(c.T_i_c.inverse().matrix(), "  ");
    s += "\n  timeshift_cam_imu: " + render_number(c.td_s);
    if (!cam.rostopic.empty()) s += "\n  rostopic: " + render_text(cam.rostopic);
  }
  return s;
}

std::string print_imu(const KalibrImu& imu) {
  std::string s;
  s += "\naccelerometer_noise_density: " + render_number(imu.noise.accel_noise_density);
  s += "\naccelerometer_random_walk: " + render_number(imu.noise.accel_random_walk);
  s += "\ngyroscope_noise_density: " + render_number(imu.noise.gyro_noise_density);
  s += "\ngyroscope_random_walk: " + render_number(imu.noise.gyro_random_walk);
  s += "\nupdate_rate: " + render_number(imu.noise.rate_hz);
  if (!imu.rostopic.empty()) s += "\nrostopic: " + render_text(imu.rostopic);
  return s;
}

std::filesystem::path resolve(const Context& ctx, const std::string& p) {
  const std::filesystem::path path(p);
  return path.is_absolute() || ctx.base_dir.empty() ? path : ctx.base_dir / path;
}

// Loads a calibration file named by the configuration key `key`. A file that cannot be read is an
// error of that key; an error inside the file names the file and its key, plus where it came from.
template <class Load>
auto load_referenced(const YamlReader& rd, const YAML::Node& n, const std::string& key, const std::filesystem::path& file,
                     std::string_view what, Load load) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) {
    rd.fail(key, n, "cannot read the " + std::string(what) + " '" + file.string() + "'" +
                        (ec ? ": " + ec.message() : std::string(": no such file")) +
                        " (relative paths start at the configuration file's folder)");
  }
  try {
    return load(file);
  } catch (const ConfigError& e) {
    throw ConfigError(e.file(), e.key_path(), e.line(), e.message() + " (the " + std::string(what) + " of " + key + " in " + rd.file() + ")");
  }
}

Field camchain_source() {
  Field f;
  f.path = "calibration.camchain";
  f.type = "path or mapping";
  f.read = [](FirmwareConfig& c, const YamlReader& rd, const YAML::Node& n, const Context& ctx) {
    c.calibration.camchain.reset();
    c.calibration.camchain_file.clear();
    if (n.IsMap()) {
      c.calibration.camchain = detail::read_kalibr_camchain(rd, n, "calibration.camchain");
      return;
    }
    const std::string p = rd.string(n, "calibration.camchain");
    if (p.empty()) return;
    const std::filesystem::path file = resolve(ctx, p);
    c.calibration.camchain = load_referenced(rd, n, "calibration.camchain", file, "Kalibr camchain",
                                             [](const std::filesystem::path& kalibr_file) { return load_kalibr_camchain(kalibr_file); });
    c.calibration.camchain_file = file.string();
  };
  f.print = [](const FirmwareConfig& c) {
    if (!c.calibration.camchain_file.empty()) return render_text(c.calibration.camchain_file);
    if (c.calibration.camchain) return print_camchain(*c.calibration.camchain);
    return std::string("\"\"");
  };
  return f;
}

Field imu_source() {
  Field f;
  f.path = "calibration.imu";
  f.type = "path or mapping";
  f.read = [](FirmwareConfig& c, const YamlReader& rd, const YAML::Node& n, const Context& ctx) {
    c.calibration.imu.reset();
    c.calibration.imu_file.clear();
    if (n.IsMap()) {
      c.calibration.imu = detail::read_kalibr_imu(rd, n, "calibration.imu");
      return;
    }
    const std::string p = rd.string(n, "calibration.imu");
    if (p.empty()) return;
    const std::filesystem::path file = resolve(ctx, p);
    c.calibration.imu = load_referenced(rd, n, "calibration.imu", file, "Kalibr imu.yaml",
                                        [](const std::filesystem::path& kalibr_file) { return load_kalibr_imu(kalibr_file); });
    c.calibration.imu_file = file.string();
  };
  f.print = [](const FirmwareConfig& c) {
    if (!c.calibration.imu_file.empty()) return render_text(c.calibration.imu_file);
    if (c.calibration.imu) return print_imu(*c.calibration.imu);
    return std::string("\"\"");
  };
  return f;
}

void add_thread(std::vector<Field>& t, const std::string& name, ThreadPlacement ThreadsConfig::*member) {
  t.push_back(integer("threads." + name + ".cpu", -1, 1023, [member](FirmwareConfig& c) -> int& { return (c.threads.*member).cpu; }));
  t.push_back(integer("threads." + name + ".priority", 0, 99,
                      [member](FirmwareConfig& c) -> int& { return (c.threads.*member).priority; }));
}


// Every key, in the order to_yaml prints them (siblings together).
std::vector<Field> make_table() {
  using F = FirmwareConfig;
  std::vector<Field> t;
  // sensors.camera
  t.push_back(choice("sensors.camera.driver", Choices<CameraDriver>{{"v4l2", CameraDriver::v4l2}, {"replay", CameraDriver::replay}},
                     [](F& c) -> CameraDriver& { return c.sensors.camera.driver; }));
  t.push_back(text("sensors.camera.device", 4096, false, [](F& c) -> std::string& { return c.sensors.camera.device; }));
  t.push_back(integer("sensors.camera.width", 1, 65535, [](F& c) -> int& { return c.sensors.camera.width_px; }));
  t.push_back(integer("sensors.camera.height", 1, 65535, [](F& c) -> int& { return c.sensors.camera.height_px; }));
  t.push_back(number("sensors.camera.rate_hz", 0.0, true, 1000.0, [](F& c) -> double& { return c.sensors.camera.rate_hz; }));
  t.push_back(choice("sensors.camera.pixel_format",
                     Choices<hal::PixelFormat>{{"grey8", hal::PixelFormat::grey8}, {"y10", hal::PixelFormat::y10},
                                               {"y16", hal::PixelFormat::y16}, {"yuyv", hal::PixelFormat::yuyv}},
                     [](F& c) -> hal::PixelFormat& { return c.sensors.camera.pixel_format; }));
  t.push_back(integer("sensors.camera.buffers", 2, 32, [](F& c) -> int& { return c.sensors.camera.buffers; }));
  t.push_back(boolean("sensors.camera.auto_exposure", [](F& c) -> bool& { return c.sensors.camera.auto_exposure; }));
  t.push_back(integer("sensors.camera.exposure_us", 1, 1'000'000, [](F& c) -> int& { return c.sensors.camera.exposure_us; }));
  // sensors.imu
  t.push_back(choice("sensors.imu.driver",
                     Choices<ImuDriver>{{"icm42688", ImuDriver::icm42688}, {"adis16448", ImuDriver::adis16448},
                                        {"hid", ImuDriver::hid}, {"replay", ImuDriver::replay}},
                     [](F& c) -> ImuDriver& { return c.sensors.imu.driver; }));
  t.push_back(text("sensors.imu.device", 4096, false, [](F& c) -> std::string& { return c.sensors.imu.device; }));
  t.push_back(text("sensors.imu.data_ready.chip", 255, true, [](F& c) -> std::string& { return c.sensors.imu.data_ready.chip; }));
  t.push_back(integer("sensors.imu.data_ready.line", -1, 65535, [](F& c) -> int& { return c.sensors.imu.data_ready.line; }));
  t.push_back(number("sensors.imu.rate_hz", 0.0, true, 10000.0, [](F& c) -> double& { return c.sensors.imu.rate_hz; }));
  t.push_back(axis_map("sensors.imu.axis_map"));
  t.push_back(number("sensors.imu.gyro_range_dps", 0.0, false, 100000.0, [](F& c) -> double& { return c.sensors.imu.gyro_range_dps; }));
  t.push_back(number("sensors.imu.accel_range_g", 0.0, false, 1000.0, [](F& c) -> double& { return c.sensors.imu.accel_range_g; }));
  // calibration
  t.push_back(camchain_source());
  t.push_back(imu_source());
  // estimator.frontend
  const std::string fe = "estimator.frontend.";
  t.push_back(choice(fe + "illumination.mode",
                     Choices<core::IlluminationNormalization>{{"clahe", core::IlluminationNormalization::kClahe},
                                                              {"histogram", core::IlluminationNormalization::kHistogramEqualize},
                                                              {"none", core::IlluminationNormalization::kNone}},
                     [](F& c) -> core::IlluminationNormalization& { return c.frontend.illumination.mode; }));
  t.push_back(number(fe + "illumination.clahe_clip_limit", 0.0, true, 100.0,
                     [](F& c) -> double& { return c.frontend.illumination.clahe_clip_limit; }));
  t.push_back(integer(fe + "illumination.clahe_tiles", 1, 64, [](F& c) -> int& { return c.frontend.illumination.clahe_tiles; }));
  t.push_back(integer(fe + "detector.max_features", 1, 10000, [](F& c) -> std::size_t& { return c.frontend.detector.max_features; }));
  t.push_back(integer(fe + "detector.grid_cols", 1, 64, [](F& c) -> int& { return c.frontend.detector.grid_cols; }));
  t.push_back(integer(fe + "detector.grid_rows", 1, 64, [](F& c) -> int& { return c.frontend.detector.grid_rows; }));
  t.push_back(integer(fe + "detector.min_distance_px", 0, 1000, [](F& c) -> int& { return c.frontend.detector.min_distance_px; }));
  t.push_back(integer(fe + "detector.border_px", 0, 1000, [](F& c) -> int& { return c.frontend.detector.border_px; }));
  t.push_back(number(fe + "detector.min_score", 0.0, false, 1.0, [](F& c) -> double& { return c.frontend.detector.min_score; }));
  t.push_back(number(fe + "detector.quality", 0.0, true, 1.0, [](F& c) -> double& { return c.frontend.detector.quality; }));
  t.push_back(integer(fe + "klt.window_px", 3, 101, [](F& c) -> int& { return c.frontend.klt.window_px; }));
  t.push_back(integer(fe + "klt.pyramid_levels", 0, 8, [](F& c) -> int& { return c.frontend.klt.pyramid_levels; }));
  t.push_back(integer(fe + "klt.max_iterations", 1, 1000, [](F& c) -> int& { return c.frontend.klt.max_iterations; }));
  t.push_back(number(fe + "klt.epsilon_px", 0.0, true, 10.0, [](F& c) -> double& { return c.frontend.klt.epsilon_px; }));
  t.push_back(number(fe + "klt.max_fb_error_px", 0.0, true, 100.0, [](F& c) -> double& { return c.frontend.klt.max_fb_error_px; }));
  t.push_back(integer(fe + "klt.backward_pyramid_levels", -1, 8,
                      [](F& c) -> int& { return c.frontend.klt.backward_pyramid_levels; }));
  t.push_back(integer(fe + "klt.border_px", 0, 1000, [](F& c) -> int& { return c.frontend.klt.border_px; }));
  t.push_back(boolean(fe + "klt.use_rotation_prior", [](F& c) -> bool& { return c.frontend.klt.use_rotation_prior; }));
  t.push_back(boolean(fe + "ransac.enabled", [](F& c) -> bool& { return c.frontend.ransac.enabled; }));
  t.push_back(number(fe + "ransac.threshold_px", 0.0, true, 100.0, [](F& c) -> double& { return c.frontend.ransac.threshold_px; }));
  t.push_back(number(fe + "ransac.confidence", 0.0, true, 0.999999, [](F& c) -> double& { return c.frontend.ransac.confidence; }));
  t.push_back(integer(fe + "ransac.max_iterations", 1, 100000, [](F& c) -> int& { return c.frontend.ransac.max_iterations; }));
  t.push_back(integer(fe + "ransac.seed", 0, 4294967295LL, [](F& c) -> unsigned& { return c.frontend.ransac.seed; }));
  t.push_back(number(fe + "stereo.max_epipolar_error_px", 0.0, true, 100.0,
                     [](F& c) -> double& { return c.frontend.stereo.max_epipolar_error_px; }));
  t.push_back(number(fe + "stereo.max_fb_error_px", 0.0, true, 100.0, [](F& c) -> double& { return c.frontend.stereo.max_fb_error_px; }));
  t.push_back(number(fe + "stereo.initial_depth_m", 0.0, true, 1000.0, [](F& c) -> double& { return c.frontend.stereo.initial_depth_m; }));
  t.push_back(number(fe + "stereo.min_depth_m", 0.0, true, 100.0, [](F& c) -> double& { return c.frontend.stereo.min_depth_m; }));
  t.push_back(number(fe + "redetect_fraction", 0.0, true, 1.0, [](F& c) -> double& { return c.frontend.redetect_fraction; }));
  // estimator.smoother
  const std::string sm = "estimator.smoother.";
  t.push_back(integer(sm + "window_keyframes", 2, 100, [](F& c) -> int& { return c.smoother.window_keyframes; }));
  t.push_back(integer(sm + "max_iterations", 1, 100, [](F& c) -> int& { return c.smoother.max_iterations; }));
  t.push_back(number(sm + "time_budget_ms", 0.0, true, 10000.0, [](F& c) -> double& { return c.smoother.time_budget_ms; }));
  t.push_back(number(sm + "keyframe_parallax_px", 0.0, false, 1000.0, [](F& c) -> double& { return c.smoother.keyframe_parallax_px; }));
  t.push_back(integer(sm + "keyframe_min_tracks", 0, 10000, [](F& c) -> int& { return c.smoother.keyframe_min_tracks; }));
  t.push_back(number(sm + "reprojection_sigma_px", 0.0, true, 100.0, [](F& c) -> double& { return c.smoother.reprojection_sigma_px; }));
  t.push_back(number(sm + "huber_threshold_px", 0.0, true, 100.0, [](F& c) -> double& { return c.smoother.huber_threshold_px; }));
  t.push_back(integer(sm + "min_observations", 2, 100, [](F& c) -> int& { return c.smoother.min_observations; }));
  t.push_back(number(sm + "imu_noise_scale", 0.0, true, 1000.0, [](F& c) -> double& { return c.smoother.imu_noise_scale; }));
  t.push_back(number(sm + "max_imu_gap_s", 0.0, true, 10.0, [](F& c) -> double& { return c.smoother.max_imu_gap_s; }));
  t.push_back(boolean(sm + "estimate_time_offset", [](F& c) -> bool& { return c.smoother.estimate_time_offset; }));
  t.push_back(number(sm + "time_offset_sigma_s", 0.0, true, 1.0, [](F& c) -> double& { return c.smoother.time_offset_sigma_s; }));
  t.push_back(number(sm + "time_offset_bound_s", 0.0, true, 1.0, [](F& c) -> double& { return c.smoother.time_offset_bound_s; }));
  t.push_back(boolean(sm + "estimate_extrinsics", [](F& c) -> bool& { return c.smoother.estimate_extrinsics; }));
  t.push_back(number(sm + "extrinsic_rotation_sigma_rad", 0.0, true, 1.0,
                     [](F& c) -> double& { return c.smoother.extrinsic_rotation_sigma_rad; }));
  t.push_back(number(sm + "extrinsic_translation_sigma_m", 0.0, true, 1.0,
                     [](F& c) -> double& { return c.smoother.extrinsic_translation_sigma_m; }));
  const std::string nh = sm + "non_holonomic.";
  t.push_back(boolean(nh + "enabled", [](F& c) -> bool& { return c.smoother.non_holonomic.enabled; }));
  t.push_back(vector3(nh + "forward_axis", true, [](F& c) -> Eigen::Vector3d& { return c.smoother.non_holonomic.forward_i; }));
  t.push_back(vector3(nh + "up_axis", true, [](F& c) -> Eigen::Vector3d& { return c.smoother.non_holonomic.up_i; }));
  t.push_back(vector3(nh + "lever_arm_m", false, [](F& c) -> Eigen::Vector3d& { return c.smoother.non_holonomic.p_i_v_m; }));
  t.push_back(number(nh + "sigma_mps", 0.0, true, 10.0, [](F& c) -> double& { return c.smoother.non_holonomic.sigma_mps; }));
  const std::string ws = sm + "wheel_speed.";
  t.push_back(boolean(ws + "enabled", [](F& c) -> bool& { return c.smoother.wheel_speed.enabled; }));
  t.push_back(number(ws + "sigma_mps", 0.0, true, 10.0, [](F& c) -> double& { return c.smoother.wheel_speed.sigma_mps; }));
  t.push_back(number(ws + "max_gap_s", 0.0, true, 10.0, [](F& c) -> double& { return c.smoother.wheel_speed.max_gap_s; }));
  t.push_back(number(ws + "scale", 0.0, true, 10.0, [](F& c) -> double& { return c.smoother.wheel_speed.scale; }));
  // estimator.initialization
  const std::string in = "estimator.initialization.";
  t.push_back(boolean(in + "dynamic", [](F& c) -> bool& { return c.initialization.dynamic; }));
  t.push_back(number(in + "dynamic_window_s", 0.0, false, 10.0, [](F& c) -> double& { return c.initialization.dynamic_window_s; }));
  t.push_back(number(in + "dynamic_frame_spacing_s", 0.0, false, 1.0,
                     [](F& c) -> double& { return c.initialization.dynamic_frame_spacing_s; }));
  t.push_back(number(in + "moving_start_after_s", 0.0, false, 600.0,
                     [](F& c) -> double& { return c.initialization.moving_start_after_s; }));
  // threads
  add_thread(t, "imu", &ThreadsConfig::imu);
  add_thread(t, "camera", &ThreadsConfig::camera);
  add_thread(t, "frontend", &ThreadsConfig::frontend);
  add_thread(t, "estimator", &ThreadsConfig::estimator);
  add_thread(t, "publisher", &ThreadsConfig::publisher);
  add_thread(t, "can_rx", &ThreadsConfig::can_rx);
  add_thread(t, "health", &ThreadsConfig::health);
  // can
  t.push_back(boolean("can.enabled", [](F& c) -> bool& { return c.can.enabled; }));
  t.push_back(text("can.interface", 15, false, [](F& c) -> std::string& { return c.can.interface; }));  // IFNAMSIZ - 1
  t.push_back(integer("can.bitrate", 10'000, 1'000'000, [](F& c) -> std::uint32_t& { return c.can.bitrate; }));
  t.push_back(boolean("can.fd", [](F& c) -> bool& { return c.can.fd; }));
  t.push_back(integer("can.data_bitrate", 10'000, 12'000'000, [](F& c) -> std::uint32_t& { return c.can.data_bitrate; }));
  t.push_back(boolean("can.classic", [](F& c) -> bool& { return c.can.classic; }));
  t.push_back(integer("can.base_id", 0, 0x7DD, [](F& c) -> std::uint32_t& { return c.can.base_id; }, true));
  t.push_back(number("can.pose_rate_hz", 0.0, true, 10000.0, [](F& c) -> double& { return c.can.pose_rate_hz; }));
  t.push_back(number("can.twist_rate_hz", 0.0, false, 10000.0, [](F& c) -> double& { return c.can.twist_rate_hz; }));
  t.push_back(boolean("can.commands", [](F& c) -> bool& { return c.can.commands; }));
  t.push_back(boolean("can.wheel_speed", [](F& c) -> bool& { return c.can.wheel_speed; }));
  // logging, stats
  t.push_back(boolean("logging.quiet", [](F& c) -> bool& { return c.logging.quiet; }));
  t.push_back(number("logging.max_messages_per_s", 0.0, true, 1000.0, [](F& c) -> double& { return c.logging.max_messages_per_s; }));
  t.push_back(text("stats.out", 4096, true, [](F& c) -> std::string& { return c.stats.out; }));
  t.push_back(number("stats.interval_s", 0.0, false, 86400.0, [](F& c) -> double& { return c.stats.interval_s; }));
  return t;
}

const std::vector<Field>& table() {
  static const std::vector<Field> t = make_table();
  return t;
}

const Field* leaf(const std::string& path) {
  for (const Field& f : table()) {
    if (f.path == path) return &f;
  }
  return nullptr;
}

bool is_section(const std::string& path) {
  const std::string prefix = path + ".";
  for (const Field& f : table()) {
    if (f.path.compare(0, prefix.size(), prefix) == 0) return true;
  }
  return false;
}

// The keys directly under section `path` ("" = top level), in table order.
std::vector<std::string> children(const std::string& path) {
  const std::string prefix = path.empty() ? std::string() : path + ".";
  std::vector<std::string> out;
  for (const Field& f : table()) {
    if (f.path.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string rest = f.path.substr(prefix.size());
    const std::string name = rest.substr(0, rest.find('.'));
    if (out.empty() || out.back() != name) {
      bool seen = false;
      for (const auto& o : out) seen = seen || o == name;
      if (!seen) out.push_back(name);
    }
  }
  return out;
}

void read_section(FirmwareConfig& c, const YamlReader& rd, const YAML::Node& map, const std::string& path,
                  const Context& ctx) {
  if (map.IsNull()) return;  // a section with everything commented out
  if (!map.IsMap()) {
    rd.fail(path, map, "expected a mapping of the keys " + [&] {
      std::string s;
      for (const auto& k : children(path)) s += (s.empty() ? "" : ", ") + k;
      return s;
    }());
  }
  std::set<std::string> seen;
  for (const auto& kv : map) {
    if (!kv.first.IsScalar()) rd.fail(path, kv.first, "expected text keys");
    const std::string& key = kv.first.Scalar();
    const std::string full = join_key(path, key);
    if (!seen.insert(key).second) rd.fail(full, kv.first, "key appears twice, expected it once");
    if (const Field* f = leaf(full)) {
      f->read(c, rd, kv.second, ctx);
    } else if (is_section(full)) {
      read_section(c, rd, kv.second, full, ctx);
    } else {
      std::string valid;
      for (const auto& k : children(path)) valid += (valid.empty() ? "" : ", ") + k;
      rd.fail(full, kv.first, "unknown key '" + key.substr(0, 40) + "'" +
                                  (path.empty() ? std::string(" at the top level") : " in " + path) +
                                  "; valid keys: " + valid);
    }
  }
}

// Line of a key path in the document, for messages about relations between keys (0 if absent).
YAML::Node find(const YAML::Node& root, const std::string& path) {
  YAML::Node n = root;
  std::size_t start = 0;
  while (start <= path.size()) {
    const std::size_t dot = path.find('.', start);
    const std::string key = path.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (!n.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
    YAML::Node next(YAML::NodeType::Undefined);
    for (const auto& kv : n) {
      if (kv.first.IsScalar() && kv.first.Scalar() == key) next = kv.second;
    }
    n = next;
    if (!n.IsDefined() || dot == std::string::npos) break;
    start = dot + 1;
  }
  return n;
}

bool whole_divider(double imu_rate_hz, double rate_hz) {
  if (rate_hz <= 0.0) return true;
  const double d = imu_rate_hz / rate_hz;
  return d >= 1.0 - 1e-9 && std::abs(d - std::round(d)) <= 1e-6 * d && std::round(d) <= 65535.0;
}

// Relations between keys, after every key was read.
void check_relations(const FirmwareConfig& c, const YamlReader& rd, const YAML::Node& root) {
  auto fail = [&](const std::string& path, const std::string& msg) { rd.fail(path, find(root, path), msg); };
  const double imu_hz = c.sensors.imu.rate_hz;
  char buf[256];
  if (!whole_divider(imu_hz, c.can.pose_rate_hz)) {
    std::snprintf(buf, sizeof buf,
                  "expected the IMU rate (sensors.imu.rate_hz = %g) divided by a whole number (a pose epoch is one IMU "
                  "sample), e.g. %g or %g, got %g",
                  imu_hz, imu_hz, imu_hz / 2.0, c.can.pose_rate_hz);
    fail("can.pose_rate_hz", buf);
  }
  if (c.can.twist_rate_hz > 0.0) {
    const bool whole = whole_divider(imu_hz, c.can.twist_rate_hz) && c.can.twist_rate_hz <= c.can.pose_rate_hz &&
                       whole_divider(c.can.pose_rate_hz, c.can.twist_rate_hz) &&
                       epoch_divider(imu_hz, c.can.twist_rate_hz) % epoch_divider(imu_hz, c.can.pose_rate_hz) == 0;
    if (!whole) {
      std::snprintf(buf, sizeof buf,
                    "expected 0 or can.pose_rate_hz (%g) divided by a whole number (Velocity/AngularRate go out with a "
                    "VIO_State, which carries the time stamp), got %g",
                    c.can.pose_rate_hz, c.can.twist_rate_hz);
      fail("can.twist_rate_hz", buf);
    }
  }
  if (c.can.enabled && !c.can.classic && !c.can.fd) {
    fail("can.classic", "can.classic and can.fd are both false, so nothing would be sent; expected one of them true "
                        "(or can.enabled: false)");
  }
  if (c.can.fd && c.can.data_bitrate < c.can.bitrate) {
    fail("can.data_bitrate", "expected a CAN FD data bitrate at least the nominal can.bitrate (" +
                                 std::to_string(c.can.bitrate) + "), got " + std::to_string(c.can.data_bitrate));
  }
  if (std::abs(c.smoother.non_holonomic.forward_i.dot(c.smoother.non_holonomic.up_i)) > 1e-3) {
    fail("estimator.smoother.non_holonomic.up_axis",
         "expected a direction orthogonal to estimator.smoother.non_holonomic.forward_axis (the vehicle's up and "
         "forward in the IMU frame)");
  }
  if (c.smoother.wheel_speed.enabled && !c.can.wheel_speed) {
    fail("estimator.smoother.wheel_speed.enabled",
         "the wheel speeds come from VIO_WheelSpeed on CAN: expected can.wheel_speed: true as well");
  }
  if (c.frontend.klt.window_px % 2 == 0) {
    fail("estimator.frontend.klt.window_px", "expected an odd window side, got " + std::to_string(c.frontend.klt.window_px));
  }
  if (!c.sensors.imu.data_ready.chip.empty() && c.sensors.imu.data_ready.line < 0) {
    fail("sensors.imu.data_ready.line", "expected the line offset (>= 0) on " + c.sensors.imu.data_ready.chip +
                                            " since sensors.imu.data_ready.chip is set");
  }
  if (c.sensors.imu.data_ready.chip.empty() && c.sensors.imu.data_ready.line >= 0) {
    fail("sensors.imu.data_ready.chip", "required key is missing: sensors.imu.data_ready.line is set, expected the "
                                        "gpiochip name (e.g. gpiochip0) too");
  }
  // Live sensors need their calibration; a replay brings its own (the dataset's sensor.yaml).
  const bool live_camera = c.sensors.camera.driver != CameraDriver::replay;
  const bool live_imu = c.sensors.imu.driver != ImuDriver::replay;
  if (live_camera && !c.calibration.camchain) {
    rd.fail("calibration.camchain", root, "required key is missing: sensors.camera.driver is " +
                                              std::string(to_string(c.sensors.camera.driver)) +
                                              ", expected a Kalibr camchain-imucam.yaml path or an inline camchain");
  }
  if (live_imu && !c.calibration.imu) {
    rd.fail("calibration.imu", root, "required key is missing: sensors.imu.driver is " +
                                         std::string(to_string(c.sensors.imu.driver)) +
                                         ", expected a Kalibr imu.yaml path or inline IMU noise parameters");
  }
  if (live_camera && c.calibration.camchain && !c.calibration.camchain->cameras.empty()) {
    const core::CameraCalibration& cam0 = c.calibration.camchain->cameras.front().calibration;
    if (cam0.width_px != c.sensors.camera.width_px || cam0.height_px != c.sensors.camera.height_px) {
      fail("sensors.camera.width", "the camera delivers " + std::to_string(c.sensors.camera.width_px) + "x" +
                                       std::to_string(c.sensors.camera.height_px) + " but cam0 of the calibration is " +
                                       std::to_string(cam0.width_px) + "x" + std::to_string(cam0.height_px) +
                                       "; expected the calibrated resolution");
    }
  }
}

}  // namespace

std::string_view to_string(CameraDriver d) { return d == CameraDriver::v4l2 ? "v4l2" : "replay"; }

std::string_view to_string(ImuDriver d) {
  switch (d) {
    case ImuDriver::icm42688: return "icm42688";
    case ImuDriver::adis16448: return "adis16448";
    case ImuDriver::hid: return "hid";
    case ImuDriver::replay: return "replay";
  }
  return "?";
}

std::uint16_t epoch_divider(double imu_rate_hz, double rate_hz) {
  if (!(rate_hz > 0.0) || !(imu_rate_hz > 0.0)) return 0;
  const double d = std::round(imu_rate_hz / rate_hz);
  return static_cast<std::uint16_t>(std::clamp(d, 1.0, 65535.0));
}

FirmwareConfig parse_firmware_config(std::string_view yaml_text, const std::string& source_name,
                                     const std::filesystem::path& base_dir) {
  const YamlReader rd(source_name);
  YAML::Node root;
  FirmwareConfig c;
  c.source = source_name;
  try {
    root = rd.load(yaml_text);
  } catch (const ConfigError&) {
    // An empty file (or comments only) is a configuration of defaults, not "not a mapping".
    bool empty_document = false;
    try {
      empty_document = yaml_text.size() <= detail::kMaxYamlBytes && YAML::Load(std::string(yaml_text)).IsNull();
    } catch (const std::exception&) {
      empty_document = false;
    }
    if (!empty_document) throw;
    root = YAML::Node(YAML::NodeType::Null);
  }
  const Context ctx{base_dir};
  read_section(c, rd, root, "", ctx);
  check_relations(c, rd, root);
  return c;
}

FirmwareConfig load_firmware_config(const std::filesystem::path& file) {
  const std::string text = detail::read_text_file(file);
  return parse_firmware_config(text, file.string(), file.parent_path());
}

std::string to_yaml(const FirmwareConfig& c) {
  std::string out = "# vio-firmware configuration, resolved from " + (c.source.empty() ? std::string("defaults") : c.source) + "\n";
  std::vector<std::string> open;  // the sections printed above the current key
  for (const Field& f : table()) {
    std::vector<std::string> parts;
    std::size_t start = 0;
    while (true) {
      const std::size_t dot = f.path.find('.', start);
      parts.push_back(f.path.substr(start, dot == std::string::npos ? std::string::npos : dot - start));
      if (dot == std::string::npos) break;
      start = dot + 1;
    }
    std::size_t common = 0;
    while (common < open.size() && common + 1 < parts.size() && open[common] == parts[common]) ++common;
    open.resize(common);
    for (std::size_t k = common; k + 1 < parts.size(); ++k) {
      out += std::string(2 * k, ' ') + parts[k] + ":\n";
      open.push_back(parts[k]);
    }
    const std::string indent(2 * (parts.size() - 1), ' ');
    const std::string value = f.print(c);
    if (value.find('\n') == std::string::npos) {
      out += indent + parts.back() + ": " + value + "\n";
    } else {
      out += indent + parts.back() + ":";
      std::size_t p = 0;
      while (p < value.size()) {
        const std::size_t nl = value.find('\n', p + 1);
        const std::string line = value.substr(p + 1, nl == std::string::npos ? std::string::npos : nl - p - 1);
        out += "\n" + indent + "  " + line;
        p = nl == std::string::npos ? value.size() : nl;
      }
      out += "\n";
    }
  }
  return out;
}

std::vector<ConfigKeyInfo> firmware_config_keys() {
  const FirmwareConfig defaults;
  std::vector<ConfigKeyInfo> out;
  for (const Field& f : table()) out.push_back({f.path, f.type, f.print(defaults), f.choices});
  return out;
}

}  // namespace vio::firmware
