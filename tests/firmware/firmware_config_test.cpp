// The board configuration (firmware/config/firmware_config.hpp): the board examples parse, the
// reference docs/config.md lists exactly the keys/types/defaults the parser has, errors name key,
// line and expectation, and the resolved print reads back to the same configuration.
#include "vio/firmware/firmware_config.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>

namespace fs = std::filesystem;
using vio::firmware::ConfigError;
using vio::firmware::FirmwareConfig;
using vio::firmware::parse_firmware_config;

namespace {

const fs::path kSourceDir = VIO_SOURCE_DIR;
const fs::path kBoards = kSourceDir / "firmware" / "config" / "boards";
const fs::path kFixtures = kSourceDir / "tests" / "firmware" / "data";

std::string read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A scratch folder holding a board file plus the Kalibr files its calibration section names.
class ScratchDir {
 public:
  ScratchDir() {
    char tmpl[] = "/tmp/vio_config_test_XXXXXX";
    const char* made = mkdtemp(tmpl);
    EXPECT_NE(made, nullptr);
    dir_ = made != nullptr ? made : "/tmp";
  }
  ~ScratchDir() {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const fs::path& path() const { return dir_; }
  fs::path write(const std::string& name, const std::string& text) const {
    std::ofstream(dir_ / name) << text;
    return dir_ / name;
  }
  void add_kalibr() const {
    const auto overwrite = fs::copy_options::overwrite_existing;
    fs::copy_file(kFixtures / "kalibr_euroc_camchain-imucam.yaml", dir_ / "camchain-imucam.yaml", overwrite);
    fs::copy_file(kFixtures / "kalibr_imu_flat.yaml", dir_ / "imu.yaml", overwrite);
  }

 private:
  fs::path dir_;
};

// The error text of parsing `yaml` (replay drivers unless the text sets others), or "" if it parsed.
std::string error_of(const std::string& yaml, const fs::path& base = {}) {
  try {
    parse_firmware_config(yaml, "cfg.yaml", base);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

const std::string kReplay = "sensors:\n  camera: {driver: replay}\n  imu: {driver: replay}\n";

std::string without_first_line(const std::string& s) { return s.substr(s.find('\n') + 1); }

}  // namespace

TEST(FirmwareConfig, EveryBoardExampleParses) {
  std::set<std::string> seen;
  for (const auto& entry : fs::directory_iterator(kBoards)) {
    if (entry.path().extension() != ".yaml") continue;
    seen.insert(entry.path().filename().string());
    ScratchDir dir;
    dir.add_kalibr();
    const fs::path copy = dir.path() / entry.path().filename();
    fs::copy_file(entry.path(), copy);
    SCOPED_TRACE(entry.path().string());
    FirmwareConfig c;
    ASSERT_NO_THROW(c = vio::firmware::load_firmware_config(copy));
    // Each example sets something other than the defaults (it is not an empty file).
    EXPECT_NE(without_first_line(vio::firmware::to_yaml(c)), without_first_line(vio::firmware::to_yaml(FirmwareConfig{})));
  }
  EXPECT_TRUE(seen.count("raspberry-pi-5.yaml"));
  EXPECT_TRUE(seen.count("jetson-orin-nano.yaml"));
  EXPECT_TRUE(seen.count("replay-euroc.yaml"));
}

TEST(FirmwareConfig, BoardExamplesSayWhatTheyMean) {
  ScratchDir dir;
  dir.add_kalibr();
  fs::copy_file(kBoards / "raspberry-pi-5.yaml", dir.path() / "pi.yaml");
  const FirmwareConfig pi = vio::firmware::load_firmware_config(dir.path() / "pi.yaml");
  EXPECT_EQ(pi.sensors.imu.driver, vio::firmware::ImuDriver::icm42688);
  EXPECT_EQ(pi.sensors.imu.data_ready.chip, "gpiochip0");
  EXPECT_EQ(pi.sensors.imu.data_ready.line, 24);
  EXPECT_EQ(pi.threads.imu.cpu, 3);
  EXPECT_EQ(pi.threads.imu.priority, 80);
  EXPECT_EQ(pi.can.base_id, 0x300u);
  EXPECT_FALSE(pi.sensors.camera.auto_exposure);
  ASSERT_TRUE(pi.calibration.camchain);
  ASSERT_EQ(pi.calibration.camchain->cameras.size(), 2u);  // the EuRoC stereo fixture
  EXPECT_EQ(fs::path(pi.calibration.camchain_file), dir.path() / "camchain-imucam.yaml");  // relative to the file
  ASSERT_TRUE(pi.calibration.imu);

  fs::copy_file(kBoards / "jetson-orin-nano.yaml", dir.path() / "jetson.yaml");
  const FirmwareConfig jetson = vio::firmware::load_firmware_config(dir.path() / "jetson.yaml");
  EXPECT_EQ(jetson.sensors.imu.axis_map, (std::array<int, 3>{1, -2, -3}));
  EXPECT_TRUE(jetson.can.fd);
  EXPECT_FALSE(jetson.can.classic);

  const FirmwareConfig replay = vio::firmware::load_firmware_config(kBoards / "replay-euroc.yaml");
  EXPECT_FALSE(replay.calibration.camchain);
  ASSERT_TRUE(replay.calibration.imu);  // inline
  EXPECT_DOUBLE_EQ(replay.calibration.imu->noise.gyro_noise_density, 1.6968e-4);
  EXPECT_TRUE(replay.calibration.imu_file.empty());
}

// docs/config.md's key table must list exactly the parser's keys, with the same type and default.
TEST(FirmwareConfig, ReferenceDocumentsEveryKey) {
  const std::string doc = read(kSourceDir / "docs" / "config.md");
  ASSERT_FALSE(doc.empty());
  // | `key` | type | `default` | meaning |
  const std::regex row(R"(^\| `([a-z_.]+)` \| ([^|]+?) \| `([^`]*)` \| (.+) \|$)");
  std::map<std::string, std::array<std::string, 3>> documented;
  std::istringstream lines(doc);
  for (std::string line; std::getline(lines, line);) {
    std::smatch m;
    if (!std::regex_match(line, m, row)) continue;
    if (m[1].str().find('.') == std::string::npos) continue;  // other tables (files)
    EXPECT_TRUE(documented.emplace(m[1].str(), std::array<std::string, 3>{m[2].str(), m[3].str(), m[4].str()}).second)
        << "documented twice: " << m[1];
  }
  const auto keys = vio::firmware::firmware_config_keys();
  ASSERT_GT(keys.size(), 60u);
  std::set<std::string> parser_keys;
  for (const auto& k : keys) {
    parser_keys.insert(k.path);
    const auto it = documented.find(k.path);
    if (it == documented.end()) {
      ADD_FAILURE() << "docs/config.md does not document key " << k.path;
      continue;
    }
    EXPECT_EQ(it->second[0], k.type) << k.path;
    EXPECT_EQ(it->second[1], k.default_value) << k.path;
    for (const auto& choice : k.choices) {
      EXPECT_NE(it->second[2].find("`" + choice + "`"), std::string::npos) << k.path << ": choice " << choice;
    }
  }
  for (const auto& [path, row_fields] : documented) {
    EXPECT_TRUE(parser_keys.count(path)) << "docs/config.md documents " << path << ", which the parser does not accept";
  }
}

// Every listed key, given alone at its default value, is accepted (the strict parser would reject
// a key it does not know) and leaves the configuration at its defaults.
TEST(FirmwareConfig, EveryListedKeyIsAccepted) {
  ScratchDir dir;
  dir.add_kalibr();
  const std::string calibration = "calibration: {camchain: camchain-imucam.yaml, imu: imu.yaml}\n";
  const std::string reference =
      without_first_line(vio::firmware::to_yaml(parse_firmware_config(calibration, "cfg.yaml", dir.path())));
  for (const auto& k : vio::firmware::firmware_config_keys()) {
    if (k.path.rfind("calibration.", 0) == 0) continue;  // given in every text below
    // Nest the dotted path: a.b.c: v -> a: {b: {c: v}}.
    std::string yaml = k.default_value;
    std::string path = k.path;
    for (std::size_t dot; (dot = path.rfind('.')) != std::string::npos; path = path.substr(0, dot)) {
      yaml = "{" + path.substr(dot + 1) + ": " + yaml + "}";
    }
    const std::string text = path + ": " + yaml + "\n" + calibration;
    try {
      const FirmwareConfig c = parse_firmware_config(text, "cfg.yaml", dir.path());
      EXPECT_EQ(without_first_line(vio::firmware::to_yaml(c)), reference) << text;
    } catch (const ConfigError& e) {
      ADD_FAILURE() << k.path << ": " << e.what() << "\nfrom: " << text;
    }
  }
}

TEST(FirmwareConfig, ResolvedPrintReadsBack) {
  ScratchDir dir;
  dir.add_kalibr();
  fs::copy_file(kBoards / "jetson-orin-nano.yaml", dir.path() / "jetson.yaml");
  const FirmwareConfig a = vio::firmware::load_firmware_config(dir.path() / "jetson.yaml");
  const std::string printed = vio::firmware::to_yaml(a);
  const FirmwareConfig b = parse_firmware_config(printed, "printed.yaml", "/nonexistent");  // paths are absolute now
  EXPECT_EQ(without_first_line(vio::firmware::to_yaml(b)), without_first_line(printed));

  // Inline calibration prints inline and reads back to the same numbers.
  const std::string camchain = read(kFixtures / "kalibr_euroc_camchain-imucam.yaml");
  std::string indented;
  std::istringstream in(camchain);
  for (std::string line; std::getline(in, line);) indented += "    " + line + "\n";
  const std::string text = kReplay + "calibration:\n  camchain:\n" + indented;
  const FirmwareConfig c = parse_firmware_config(text, "inline.yaml", {});
  ASSERT_TRUE(c.calibration.camchain);
  const FirmwareConfig d = parse_firmware_config(vio::firmware::to_yaml(c), "printed.yaml", {});
  ASSERT_TRUE(d.calibration.camchain);
  ASSERT_EQ(d.calibration.camchain->cameras.size(), c.calibration.camchain->cameras.size());
  for (std::size_t k = 0; k < c.calibration.camchain->cameras.size(); ++k) {
    const auto& x = c.calibration.camchain->cameras[k].calibration;
    const auto& y = d.calibration.camchain->cameras[k].calibration;
    EXPECT_EQ(x.fx_px, y.fx_px);
    EXPECT_EQ(x.distortion, y.distortion);
    EXPECT_LT((x.T_i_c.matrix() - y.T_i_c.matrix()).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(FirmwareConfig, DefaultsAreTheDocumentedOnes) {
  const FirmwareConfig c = parse_firmware_config(kReplay, "cfg.yaml", {});
  EXPECT_EQ(c.threads.imu.priority, 80);
  EXPECT_EQ(c.threads.publisher.priority, 78);
  EXPECT_EQ(c.threads.camera.priority, 70);
  EXPECT_EQ(c.threads.estimator.priority, 60);
  EXPECT_EQ(c.threads.health.priority, 0);
  EXPECT_EQ(c.threads.imu.cpu, -1);
  EXPECT_EQ(c.can.pose_rate_hz, 200.0);
  EXPECT_EQ(c.can.base_id, 0x300u);
  EXPECT_EQ(c.sensors.imu.axis_map, (std::array<int, 3>{1, 2, 3}));
  EXPECT_EQ(c.frontend.detector.max_features, vio::core::FrontEndConfig{}.detector.max_features);
  EXPECT_EQ(c.smoother.window_keyframes, vio::core::SmootherConfig{}.window_keyframes);
  // An empty (or comments-only) file is the defaults; with the default live drivers that means
  // the calibration is missing, and the error says so.
  EXPECT_NE(error_of("# nothing here\n").find("'calibration.camchain': required key is missing"), std::string::npos);
}

TEST(FirmwareConfig, ErrorsNameKeyLineAndExpectation) {
  auto has = [](const std::string& err, const std::string& part) {
    EXPECT_NE(err.find(part), std::string::npos) << "error: '" << err << "'\nexpected to contain: '" << part << "'";
  };
  // Unknown key: named, with the valid ones of its section.
  std::string e = error_of(kReplay + "can:\n  enabled: true\n  bit_rate: 500000\n");
  has(e, "cfg.yaml:6: 'can.bit_rate': unknown key 'bit_rate' in can; valid keys: enabled, interface, bitrate");
  has(error_of("sensor: {}\n"), "unknown key 'sensor' at the top level; valid keys: sensors, calibration, estimator");
  // Wrong type / range.
  has(error_of(kReplay + "threads:\n  imu: {priority: 100}\n"), "cfg.yaml:5: 'threads.imu.priority': expected a whole number in [0, 99], got 100");
  has(error_of(kReplay + "threads:\n  imu: {cpu: 1.5}\n"), "'threads.imu.cpu': expected a whole number in [-1, 1023], got '1.5'");
  has(error_of(kReplay + "can: {fd: yes}\n"), "'can.fd': expected true or false, got 'yes'");
  has(error_of(kReplay + "can: {pose_rate_hz: fast}\n"), "'can.pose_rate_hz': expected a number, got 'fast'");
  has(error_of(kReplay + "can: {pose_rate_hz: 0}\n"), "'can.pose_rate_hz': expected a number in (0.0, 10000.0], got 0");
  has(error_of(kReplay + "can: {base_id: 0x7DE}\n"), "'can.base_id': expected a whole number in [0x0, 0x7DD], got 0x7DE");
  // The non-holonomic factor's axes: unit directions, orthogonal to each other; the lever arm any 3-vector.
  has(error_of(kReplay + "estimator: {smoother: {non_holonomic: {forward_axis: [1, 1, 0]}}}\n"),
      "'estimator.smoother.non_holonomic.forward_axis': expected a unit vector (a direction), got norm 1.41421");
  has(error_of(kReplay + "estimator: {smoother: {non_holonomic: {up_axis: [1, 0, 0]}}}\n"),
      "'estimator.smoother.non_holonomic.up_axis': expected a direction orthogonal to estimator.smoother.non_holonomic.forward_axis");
  has(error_of(kReplay + "estimator: {smoother: {non_holonomic: {lever_arm_m: [0, 1]}}}\n"),
      "'estimator.smoother.non_holonomic.lever_arm_m'");
  {
    const FirmwareConfig c = parse_firmware_config(
        kReplay + "estimator: {smoother: {non_holonomic: {enabled: true, forward_axis: [0, 0, 1], up_axis: [1, 0, 0], "
                  "lever_arm_m: [-0.2, 0, -0.3], sigma_mps: 0.1}}}\n",
        "cfg.yaml", {});
    EXPECT_TRUE(c.smoother.non_holonomic.enabled);
    EXPECT_EQ(c.smoother.non_holonomic.forward_i, Eigen::Vector3d(0, 0, 1));
    EXPECT_EQ(c.smoother.non_holonomic.p_i_v_m, Eigen::Vector3d(-0.2, 0, -0.3));
    EXPECT_DOUBLE_EQ(c.smoother.non_holonomic.sigma_mps, 0.1);
  }
  // The hard bound on an estimated td: (0, 1] s.
  has(error_of(kReplay + "estimator: {smoother: {time_offset_bound_s: 0}}\n"),
      "'estimator.smoother.time_offset_bound_s': expected a number in (0.0, 1.0], got 0");
  EXPECT_DOUBLE_EQ(parse_firmware_config(kReplay + "estimator: {smoother: {time_offset_bound_s: 0.01}}\n", "cfg.yaml", {})
                       .smoother.time_offset_bound_s,
                   0.01);
  // The wheel-speed factor: positive sigma, gap and scale; its speeds come from CAN.
  has(error_of(kReplay + "estimator: {smoother: {wheel_speed: {sigma_mps: 0}}}\n"),
      "'estimator.smoother.wheel_speed.sigma_mps': expected a number in (0.0, 10.0], got 0");
  has(error_of(kReplay + "estimator: {smoother: {wheel_speed: {scale: -1}}}\n"),
      "'estimator.smoother.wheel_speed.scale'");
  has(error_of(kReplay + "estimator: {smoother: {wheel_speed: {enabled: true}}}\n"),
      "'estimator.smoother.wheel_speed.enabled': the wheel speeds come from VIO_WheelSpeed on CAN: expected "
      "can.wheel_speed: true as well");
  {
    const FirmwareConfig c = parse_firmware_config(
        kReplay + "can: {wheel_speed: true}\nestimator: {smoother: {wheel_speed: {enabled: true, sigma_mps: 0.02, "
                  "max_gap_s: 0.2, scale: 1.05}}}\n",
        "cfg.yaml", {});
    EXPECT_TRUE(c.smoother.wheel_speed.enabled);
    EXPECT_DOUBLE_EQ(c.smoother.wheel_speed.sigma_mps, 0.02);
    EXPECT_DOUBLE_EQ(c.smoother.wheel_speed.max_gap_s, 0.2);
    EXPECT_DOUBLE_EQ(c.smoother.wheel_speed.scale, 1.05);
  }
  has(error_of(kReplay + "can: {interface: abcdefghijklmnop}\n"), "'can.interface': expected at most 15 characters");
  has(error_of(kReplay + "estimator: {frontend: {illumination: {mode: gamma}}}\n"),
      "'estimator.frontend.illumination.mode': expected one of clahe, histogram, none, got 'gamma'");
  has(error_of(kReplay + "threads: [1, 2]\n"), "'threads': expected a mapping of the keys imu, camera, frontend, estimator, publisher, can_rx, health");
  has(error_of(kReplay + "can: {enabled: true, enabled: false}\n"), "'can.enabled': key appears twice");
  has(error_of("sensors: {camera: {driver: replay}, imu: {driver: replay, axis_map: [x, y]}}\n"),
      "'sensors.imu.axis_map': expected a list of 3 sensor axes");
  has(error_of("sensors: {camera: {driver: replay}, imu: {driver: replay, axis_map: [x, x, z]}}\n"), "each sensor axis must appear once");
  has(error_of("sensors: {camera: {driver: replay}, imu: {driver: replay, axis_map: [x, y, -z]}}\n"), "is a reflection");
  has(error_of("sensors: {camera: {driver: replay}, imu: {driver: replay, axis_map: [x, w, z]}}\n"), "'sensors.imu.axis_map[1]'");
  // Relations.
  has(error_of(kReplay + "can: {pose_rate_hz: 70}\n"), "'can.pose_rate_hz': expected the IMU rate (sensors.imu.rate_hz = 200) divided by a whole number");
  has(error_of(kReplay + "can: {pose_rate_hz: 100, twist_rate_hz: 40}\n"), "'can.twist_rate_hz': expected 0 or can.pose_rate_hz (100)");
  has(error_of(kReplay + "can: {classic: false}\n"), "'can.classic': can.classic and can.fd are both false");
  has(error_of(kReplay + "estimator: {frontend: {klt: {window_px: 20}}}\n"), "'estimator.frontend.klt.window_px': expected an odd window side");
  has(error_of("sensors: {camera: {driver: replay}, imu: {driver: replay, data_ready: {chip: gpiochip0}}}\n"),
      "'sensors.imu.data_ready.line': expected the line offset");
  // Required with live sensors.
  has(error_of("sensors: {imu: {driver: replay}}\n"), "'calibration.camchain': required key is missing: sensors.camera.driver is v4l2");
  has(error_of("sensors: {camera: {driver: replay}}\n"), "'calibration.imu': required key is missing: sensors.imu.driver is icm42688");
  // Syntax errors keep their line.
  has(error_of("sensors:\n  camera: {driver: replay\n"), "cfg.yaml:");
  has(error_of("sensors:\n  camera: {driver: replay\n"), "YAML syntax error");
}

TEST(FirmwareConfig, CalibrationErrorsNameTheirSource) {
  ScratchDir dir;
  auto has = [](const std::string& err, const std::string& part) {
    EXPECT_NE(err.find(part), std::string::npos) << "error: '" << err << "'\nexpected to contain: '" << part << "'";
  };
  has(error_of(kReplay + "calibration: {camchain: missing.yaml}\n", dir.path()),
      "'calibration.camchain': cannot read the Kalibr camchain '" + (dir.path() / "missing.yaml").string() + "'");
  // An error inside the referenced file names that file and key, and where it was referenced.
  dir.write("imu.yaml", "accelerometer_noise_density: 2.0e-3\n");
  has(error_of(kReplay + "calibration: {imu: imu.yaml}\n", dir.path()), "imu.yaml");
  has(error_of(kReplay + "calibration: {imu: imu.yaml}\n", dir.path()), "'accelerometer_random_walk': required key is missing");
  has(error_of(kReplay + "calibration: {imu: imu.yaml}\n", dir.path()), "(the Kalibr imu.yaml of calibration.imu in cfg.yaml)");
  // Inline: key paths continue into the Kalibr content.
  has(error_of(kReplay + "calibration:\n  camchain:\n    cam0: {camera_model: pinhole, intrinsics: [1, 2, 3]}\n"),
      "cfg.yaml:6: 'calibration.camchain.cam0.intrinsics': expected a list of 4 numbers");
  // A live camera must deliver the calibrated resolution.
  dir.add_kalibr();
  has(error_of("sensors: {camera: {width: 640}, imu: {driver: replay}}\ncalibration: {camchain: camchain-imucam.yaml}\n", dir.path()),
      "'sensors.camera.width': the camera delivers 640x480 but cam0 of the calibration is 752x480");
}

TEST(FirmwareConfig, EpochDividers) {
  EXPECT_EQ(vio::firmware::epoch_divider(200.0, 200.0), 1);
  EXPECT_EQ(vio::firmware::epoch_divider(200.0, 50.0), 4);
  EXPECT_EQ(vio::firmware::epoch_divider(200.0, 0.0), 0);
  EXPECT_EQ(vio::firmware::epoch_divider(1000.0, 200.0), 5);
}
