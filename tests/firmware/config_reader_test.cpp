// Calibration readers: the real EuRoC sensor.yaml files, hand-written Kalibr fixtures of the same rig
// (both readers must agree), and the error messages for malformed input.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "vio/core/camera/camera_model.hpp"
#include "vio/firmware/config_error.hpp"
#include "vio/firmware/euroc_sensor.hpp"
#include "vio/firmware/kalibr_camchain.hpp"
#include "vio/firmware/kalibr_imu.hpp"

namespace vio::firmware {
namespace {

namespace fs = std::filesystem;
using core::CameraModelType;

const fs::path kMav0 = fs::path(VIO_SHARED_DATA_DIR) / "euroc_micro_v101" / "mav0";
const fs::path kFixtures = fs::path(VIO_CONFIG_FIXTURE_DIR);
const fs::path kCorpus = fs::path(VIO_FUZZ_CORPUS_DIR);

#define SKIP_WITHOUT_EUROC()                                                                       \
  if (!fs::exists(kMav0 / "cam0" / "sensor.yaml")) {                                                \
    GTEST_SKIP() << "EuRoC reference data not found at " << kMav0 << " (../shared/data next to the " \
                 << "source root); skipping";                                                      \
  }

std::string read_file(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Replaces the single occurrence of `from`; fails the test if it is not there exactly once.
std::string replace_once(std::string text, const std::string& from, const std::string& to) {
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << "fixture does not contain: " << from;
  if (pos == std::string::npos) return text;
  EXPECT_EQ(text.find(from, pos + 1), std::string::npos) << "fixture contains more than once: " << from;
  return text.replace(pos, from.size(), to);
}

// The ConfigError of parsing `text` with `parse`; fails the test when parsing succeeds.
template <typename Parse>
ConfigError error_of(Parse parse, const std::string& text) {
  try {
    parse(text);
  } catch (const ConfigError& e) {
    return e;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected ConfigError, got another exception: " << e.what();
    return ConfigError("", "", 0, "");
  }
  ADD_FAILURE() << "expected ConfigError, parsing succeeded";
  return ConfigError("", "", 0, "");
}

ConfigError camchain_error(const std::string& text) {
  return error_of([](const std::string& t) { parse_kalibr_camchain(t, "test_camchain.yaml"); }, text);
}
ConfigError euroc_camera_error(const std::string& text) {
  return error_of([](const std::string& t) { parse_euroc_camera(t, "cam0/sensor.yaml"); }, text);
}
ConfigError imu_error(const std::string& text) {
  return error_of([](const std::string& t) { parse_kalibr_imu(t, "imu.yaml"); }, text);
}

std::string kalibr_euroc_text() { return read_file(kFixtures / "kalibr_euroc_camchain-imucam.yaml"); }

double rotation_distance_rad(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return Eigen::AngleAxisd(a.rotation().transpose() * b.rotation()).angle();
}

// ---------------------------------------------------------------------------------------------
// EuRoC sensor.yaml, real files.

TEST(EurocSensor, Cam0MatchesTheFile) {
  SKIP_WITHOUT_EUROC();
  const EurocCamera cam = load_euroc_camera(kMav0 / "cam0" / "sensor.yaml");
  const core::CameraCalibration& c = cam.calibration;
  EXPECT_EQ(c.name, "cam0");
  EXPECT_EQ(c.model, CameraModelType::kPinholeRadtan);
  EXPECT_EQ(c.width_px, 752);
  EXPECT_EQ(c.height_px, 480);
  EXPECT_DOUBLE_EQ(c.rate_hz, 20.0);
  EXPECT_DOUBLE_EQ(c.fx_px, 458.654);
  EXPECT_DOUBLE_EQ(c.fy_px, 457.296);
  EXPECT_DOUBLE_EQ(c.cx_px, 367.215);
  EXPECT_DOUBLE_EQ(c.cy_px, 248.375);
  EXPECT_DOUBLE_EQ(c.distortion[0], -0.28340811);
  EXPECT_DOUBLE_EQ(c.distortion[1], 0.07395907);
  EXPECT_DOUBLE_EQ(c.distortion[2], 0.00019359);
  EXPECT_DOUBLE_EQ(c.distortion[3], 1.76187114e-05);
  // T_BS translation and rotation as printed in the file (rotation re-orthonormalised: tiny change).
  EXPECT_LT((cam.T_B_c.translation() - Eigen::Vector3d(-0.0216401454975, -0.064676986768, 0.00981073058949)).norm(),
            1e-15);
  Eigen::Matrix3d R_file;
  R_file << 0.0148655429818, -0.999880929698, 0.00414029679422, 0.999557249008, 0.0149672133247, 0.025715529948,
      -0.0257744366974, 0.00375618835797, 0.999660727178;
  EXPECT_LT((cam.T_B_c.linear() - R_file).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((cam.T_B_c.linear().transpose() * cam.T_B_c.linear() - Eigen::Matrix3d::Identity()).norm(), 1e-14);
  // Camera z (optical axis) points along body +x: the VI-sensor looks forward.
  EXPECT_GT(cam.T_B_c.linear()(0, 2), -0.1);
  EXPECT_NO_THROW(core::CameraModel{c});
}

TEST(EurocSensor, Imu0MatchesTheFile) {
  SKIP_WITHOUT_EUROC();
  const EurocImu imu = load_euroc_imu(kMav0 / "imu0" / "sensor.yaml");
  EXPECT_DOUBLE_EQ(imu.noise.rate_hz, 200.0);
  EXPECT_DOUBLE_EQ(imu.noise.gyro_noise_density, 1.6968e-04);
  EXPECT_DOUBLE_EQ(imu.noise.gyro_random_walk, 1.9393e-05);
  EXPECT_DOUBLE_EQ(imu.noise.accel_noise_density, 2.0e-3);
  EXPECT_DOUBLE_EQ(imu.noise.accel_random_walk, 3.0e-3);
  EXPECT_TRUE(imu.T_B_i.matrix().isIdentity(0.0));
}

TEST(EurocSensor, RigBaselineIsElevenCentimetres) {
  SKIP_WITHOUT_EUROC();
  const EurocRig rig = load_euroc_rig(kMav0);
  EXPECT_EQ(rig.stereo.cam1.name, "cam1");
  EXPECT_DOUBLE_EQ(rig.stereo.cam1.fx_px, 457.587);
  EXPECT_DOUBLE_EQ(rig.stereo.cam1.distortion[3], -3.55590700e-05);
  // Translations of cam0 and cam1 T_BS differ by 0.1101 m (the VI-sensor's stereo baseline).
  EXPECT_NEAR(rig.stereo.baseline_m(), 0.110078, 1e-5);
  // cam1 sits to the right of cam0: in cam1 coordinates the cam0 origin is at negative x.
  EXPECT_LT(rig.stereo.T_c1_c0().translation().x(), -0.10);
  EXPECT_DOUBLE_EQ(rig.imu.rate_hz, 200.0);
}

TEST(EurocSensor, CameraReaderRejectsTheImuFile) {
  SKIP_WITHOUT_EUROC();
  const std::string imu_text = read_file(kMav0 / "imu0" / "sensor.yaml");
  const ConfigError e = euroc_camera_error(imu_text);
  EXPECT_EQ(e.key_path(), "sensor_type");
  EXPECT_NE(std::string(e.what()).find("expected 'camera', got 'imu'"), std::string::npos) << e.what();
}

TEST(EurocSensor, ErrorsNameKeyAndExpectation) {
  SKIP_WITHOUT_EUROC();
  const std::string good = read_file(kMav0 / "cam0" / "sensor.yaml");
  {
    const ConfigError e = euroc_camera_error(replace_once(good, "rows: 4", "rows: 3"));
    EXPECT_EQ(e.key_path(), "T_BS");
    EXPECT_NE(std::string(e.what()).find("rows: 3"), std::string::npos) << e.what();
  }
  {
    const ConfigError e =
        euroc_camera_error(replace_once(good, "0.0, 0.0, 0.0, 1.0]", "0.0, 0.0, 0.0]"));
    EXPECT_EQ(e.key_path(), "T_BS.data");
    EXPECT_NE(std::string(e.what()).find("expected a list of 16 numbers (4x4, row-major), got 15"), std::string::npos)
        << e.what();
    EXPECT_EQ(e.line(), 10);  // `data:` starts on line 10 of the file
    EXPECT_NE(std::string(e.what()).find("cam0/sensor.yaml:10:"), std::string::npos) << e.what();
  }
  {
    const ConfigError e = euroc_camera_error(replace_once(good, "radial-tangential", "fov"));
    EXPECT_EQ(e.key_path(), "distortion_model");
    EXPECT_NE(std::string(e.what()).find("unsupported distortion model 'fov'"), std::string::npos) << e.what();
  }
  {
    const ConfigError e = euroc_camera_error(replace_once(good, "rate_hz: 20", "rate_hz: -20"));
    EXPECT_EQ(e.key_path(), "rate_hz");
  }
  {
    const ConfigError e = euroc_camera_error(replace_once(good, "resolution: [752, 480]", "resolution: [752.5, 480]"));
    EXPECT_EQ(e.key_path(), "resolution");
    EXPECT_NE(std::string(e.what()).find("whole pixel counts"), std::string::npos) << e.what();
  }
}

// ---------------------------------------------------------------------------------------------
// Kalibr camchain-imucam.yaml.

TEST(KalibrCamchain, EurocFixtureAgreesWithTheEurocReader) {
  SKIP_WITHOUT_EUROC();
  const KalibrCamchain chain = load_kalibr_camchain(kFixtures / "kalibr_euroc_camchain-imucam.yaml");
  ASSERT_EQ(chain.cameras.size(), 2u);
  const EurocRig euroc = load_euroc_rig(kMav0);
  const core::CameraCalibration* from_euroc[2] = {&euroc.stereo.cam0, &euroc.stereo.cam1};
  for (std::size_t i = 0; i < 2; ++i) {
    const core::CameraCalibration& k = chain.cameras[i].calibration;
    const core::CameraCalibration& e = *from_euroc[i];
    SCOPED_TRACE(k.name);
    EXPECT_EQ(k.name, e.name);
    EXPECT_EQ(k.model, e.model);
    EXPECT_EQ(k.width_px, e.width_px);
    EXPECT_EQ(k.height_px, e.height_px);
    EXPECT_DOUBLE_EQ(k.fx_px, e.fx_px);
    EXPECT_DOUBLE_EQ(k.fy_px, e.fy_px);
    EXPECT_DOUBLE_EQ(k.cx_px, e.cx_px);
    EXPECT_DOUBLE_EQ(k.cy_px, e.cy_px);
    for (std::size_t j = 0; j < 4; ++j) EXPECT_DOUBLE_EQ(k.distortion[j], e.distortion[j]);
    // Kalibr stores the inverse transform (T_cam_imu); inverted back it must be EuRoC's T_BS.
    EXPECT_LT((k.T_i_c.translation() - e.T_i_c.translation()).norm(), 1e-12);
    EXPECT_LT(rotation_distance_rad(k.T_i_c, e.T_i_c), 1e-12);
    EXPECT_DOUBLE_EQ(k.td_s, 0.0);
  }
  EXPECT_EQ(chain.cameras[0].rostopic, "/cam0/image_raw");
  EXPECT_EQ(chain.cameras[1].rostopic, "/cam1/image_raw");
  const core::StereoRig rig = chain.stereo_rig();
  EXPECT_LT((rig.T_c1_c0().matrix() - euroc.stereo.T_c1_c0().matrix()).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(KalibrCamchain, EquidistantFixture) {
  const KalibrCamchain chain = load_kalibr_camchain(kFixtures / "kalibr_equidistant_camchain-imucam.yaml");
  ASSERT_EQ(chain.cameras.size(), 1u);
  const core::CameraCalibration& c = chain.cameras[0].calibration;
  EXPECT_EQ(c.model, CameraModelType::kPinholeEquidistant);
  EXPECT_EQ(c.width_px, 512);
  EXPECT_DOUBLE_EQ(c.distortion[3], 0.00020293673591811182);
  EXPECT_DOUBLE_EQ(c.td_s, -0.0052637);
  EXPECT_DOUBLE_EQ(c.rate_hz, 0.0);  // Kalibr has no frame rate
  // T_cam_imu was printed to 8 decimals; the reader projected it to an exact rotation.
  const Eigen::Matrix3d R = c.T_i_c.linear();
  EXPECT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 1e-14);
  // T_i_c is the inverse of T_cam_imu: the IMU origin maps to the printed T_cam_imu translation.
  const Eigen::Vector3d imu_origin_in_cam = c.T_i_c.inverse() * Eigen::Vector3d::Zero();
  EXPECT_LT((imu_origin_in_cam - Eigen::Vector3d(0.0452, -0.0071, -0.0123)).norm(), 1e-7);
  // Camera z axis is (close to) IMU x (third row of R_c_i = [0.99997699 ...]).
  EXPECT_NEAR(R(0, 2), 0.99997699, 1e-7);
  EXPECT_THROW(chain.stereo_rig(), ConfigError);
  EXPECT_NO_THROW(core::CameraModel{c});
}

TEST(KalibrCamchain, ErrorNamesFileKeyLineAndExpectation) {
  const std::string text = replace_once(kalibr_euroc_text(), "intrinsics: [458.654, 457.296, 367.215, 248.375]",
                                        "intrinsics: [458.654, 457.296, 367.215]");
  const ConfigError e = camchain_error(text);
  EXPECT_EQ(e.file(), "test_camchain.yaml");
  EXPECT_EQ(e.key_path(), "cam0.intrinsics");
  EXPECT_EQ(e.line(), 14);
  EXPECT_EQ(std::string(e.what()),
            "test_camchain.yaml:14: 'cam0.intrinsics': expected a list of 4 numbers [fu fv pu pv], got 3");
}

TEST(KalibrCamchain, RejectsBadValues) {
  const std::string good = kalibr_euroc_text();
  struct Case {
    std::string from, to, key, message_part;
  };
  const Case cases[] = {
      {"intrinsics: [458.654,", "intrinsics: [-458.654,", "cam0.intrinsics", "positive focal lengths"},
      {"intrinsics: [457.587, 456.134, 379.999, 255.238]", "intrinsics: [457.587, abc, 379.999, 255.238]",
       "cam1.intrinsics[1]", "expected a number, got 'abc'"},
      {"intrinsics: [457.587, 456.134, 379.999, 255.238]", "intrinsics: [457.587, .nan, 379.999, 255.238]",
       "cam1.intrinsics[1]", "finite"},
      {"camera_model: pinhole\n  distortion_coeffs: [-0.28340811", "camera_model: omni\n  distortion_coeffs: [-0.28340811",
       "cam0.camera_model", "unsupported camera_model 'omni'"},
      {"distortion_model: radtan\n  intrinsics: [458.654", "distortion_model: fov\n  intrinsics: [458.654",
       "cam0.distortion_model", "expected one of radtan, equidistant, none"},
      {"1.76187114e-05]", "1.76187114e-05, 0.001]", "cam0.distortion_coeffs",
       "expected a list of 4 numbers [k1 k2 p1 p2] for radtan, got 5"},
      {"resolution: [752, 480]\n  rostopic: /cam0", "resolution: [752]\n  rostopic: /cam0", "cam0.resolution",
       "expected a list of 2 numbers [width height], got 1"},
      {"  - [0.0148655429818, 0.999557249008, -0.0257744366974, 0.065222909535508]\n",
       "  - [0.0148655429818, 0.999557249008, -0.0257744366974, 0.065222909535508]\n  - [1, 2, 3, 4]\n",
       "cam0.T_cam_imu", "expected a 4x4 matrix as a list of 4 rows of 4 numbers, got a list of 5 items"},
      // Row scaled by 1.01: not a rotation, not rounding either.
      {"[0.0148655429818, 0.999557249008, -0.0257744366974,", "[0.015014198, 1.009552821, -0.026032181,",
       "cam0.T_cam_imu", "not orthonormal"},
      // First row negated: determinant -1.
      {"[0.0148655429818, 0.999557249008, -0.0257744366974,", "[-0.0148655429818, -0.999557249008, 0.0257744366974,",
       "cam0.T_cam_imu", "reflection"},
      {"  - [0.0, 0.0, 0.0, 1.0]\n  cam_overlaps: [1]", "  - [0.0, 0.0, 1.0, 1.0]\n  cam_overlaps: [1]",
       "cam0.T_cam_imu", "bottom row [0 0 0 1]"},
      // cam1's stored T_cn_cnm1 moved by 1 cm: no longer the chain of the two T_cam_imu.
      {"-0.110073808127139]", "-0.120073808127139]", "cam1.T_cn_cnm1", "disagrees with T_cam_imu"},
      {"cam1:\n", "cam2:\n", "cam1", "without gaps"},
      {"timeshift_cam_imu: 0.0\ncam1:", "timeshift_cam_imu: 5.0\ncam1:", "cam0.timeshift_cam_imu", "at most 1 s"},
      {"  rostopic: /cam1/image_raw\n", "  rostopic: /cam1/image_raw\n  intrinsics: [1, 2, 3, 4]\n",
       "cam1.intrinsics", "key appears twice"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.to);
    const ConfigError e = camchain_error(replace_once(good, c.from, c.to));
    EXPECT_EQ(e.key_path(), c.key) << e.what();
    EXPECT_NE(std::string(e.what()).find(c.message_part), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("test_camchain.yaml"), std::string::npos) << e.what();
    EXPECT_GT(e.line(), 0) << e.what();
  }
}

TEST(KalibrCamchain, MissingKeysAreNamed) {
  const std::string good = kalibr_euroc_text();
  {
    // Drop cam0's T_cam_imu block (5 lines).
    const auto start = good.find("  T_cam_imu:");
    const auto end = good.find("  cam_overlaps");
    std::string text = good;
    text.erase(start, end - start);
    const ConfigError e = camchain_error(text);
    EXPECT_EQ(e.key_path(), "cam0.T_cam_imu");
    EXPECT_NE(std::string(e.what()).find("required key is missing"), std::string::npos) << e.what();
  }
  {
    const ConfigError e = camchain_error("cam0:\n  camera_model: pinhole\n");
    EXPECT_EQ(e.key_path(), "cam0.intrinsics");
  }
  {
    const ConfigError e = camchain_error("imu0:\n  update_rate: 200\n");
    EXPECT_EQ(e.key_path(), "cam0");
  }
}

TEST(KalibrCamchain, SmallRotationRoundingIsAcceptedAndRepaired) {
  // 1e-5 off in one entry: rounding-level, accepted; the result is an exact rotation near the input.
  const std::string text = replace_once(kalibr_euroc_text(), "0.999557249008, -0.0257744366974, 0.065222909535508",
                                        "0.999567249008, -0.0257744366974, 0.065222909535508");
  const KalibrCamchain chain = parse_kalibr_camchain(text, "rounded.yaml");
  const Eigen::Matrix3d R = chain.cameras[0].calibration.T_i_c.linear();
  EXPECT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 1e-14);
  EXPECT_NEAR(R.determinant(), 1.0, 1e-14);
}

TEST(KalibrCamchain, SyntaxAndShapeErrors) {
  {
    const ConfigError e = camchain_error("cam0:\n  intrinsics: [1, 2\n  resolution: [3, 4]\n");
    EXPECT_NE(std::string(e.what()).find("YAML syntax error"), std::string::npos) << e.what();
    EXPECT_GT(e.line(), 0);
  }
  {
    const ConfigError e = camchain_error("");
    EXPECT_NE(std::string(e.what()).find("expected a YAML mapping at the top level"), std::string::npos) << e.what();
  }
  {
    const ConfigError e = camchain_error("- 1\n- 2\n");
    EXPECT_NE(std::string(e.what()).find("got a list of 2 items"), std::string::npos) << e.what();
  }
  {
    const ConfigError e = camchain_error("cam0: 7\n");
    EXPECT_EQ(e.key_path(), "cam0");
  }
  {
    const ConfigError e = camchain_error(std::string(100000, '[') + "\n");
    EXPECT_FALSE(std::string(e.what()).empty());
  }
  {
    const ConfigError e = camchain_error(std::string((1u << 20) + 1u, '#'));
    EXPECT_NE(std::string(e.what()).find("at most 1048576 bytes"), std::string::npos) << e.what();
  }
  EXPECT_THROW(load_kalibr_camchain(kFixtures / "no_such_file.yaml"), ConfigError);
}

// ---------------------------------------------------------------------------------------------
// Kalibr imu.yaml.

TEST(KalibrImu, FlatAndNestedFormsGiveTheEurocNoise) {
  const KalibrImu flat = load_kalibr_imu(kFixtures / "kalibr_imu_flat.yaml");
  const KalibrImu nested = load_kalibr_imu(kFixtures / "kalibr_imu_nested.yaml");
  for (const KalibrImu* imu : {&flat, &nested}) {
    EXPECT_DOUBLE_EQ(imu->noise.gyro_noise_density, 1.6968e-04);
    EXPECT_DOUBLE_EQ(imu->noise.gyro_random_walk, 1.9393e-05);
    EXPECT_DOUBLE_EQ(imu->noise.accel_noise_density, 2.0e-3);
    EXPECT_DOUBLE_EQ(imu->noise.accel_random_walk, 3.0e-3);
    EXPECT_DOUBLE_EQ(imu->noise.rate_hz, 200.0);
    EXPECT_EQ(imu->rostopic, "/imu0");
  }
  if (fs::exists(kMav0 / "imu0" / "sensor.yaml")) {
    const EurocImu euroc = load_euroc_imu(kMav0 / "imu0" / "sensor.yaml");
    EXPECT_DOUBLE_EQ(euroc.noise.gyro_noise_density, flat.noise.gyro_noise_density);
    EXPECT_DOUBLE_EQ(euroc.noise.accel_random_walk, flat.noise.accel_random_walk);
  }
}

TEST(KalibrImu, Errors) {
  const std::string nested = read_file(kFixtures / "kalibr_imu_nested.yaml");
  {
    const ConfigError e = imu_error(replace_once(nested, "gyroscope_noise_density: 0.00016968",
                                                 "gyroscope_noise_density: -0.00016968"));
    EXPECT_EQ(e.key_path(), "imu0.gyroscope_noise_density");
    EXPECT_NE(std::string(e.what()).find("expected a positive value in rad/s/sqrt(Hz)"), std::string::npos)
        << e.what();
    EXPECT_EQ(e.line(), 10);
  }
  {
    const ConfigError e = imu_error(replace_once(nested, "  update_rate: 200.0\n", ""));
    EXPECT_EQ(e.key_path(), "imu0.update_rate");
    EXPECT_NE(std::string(e.what()).find("required key is missing"), std::string::npos) << e.what();
  }
  {
    const ConfigError e = imu_error("accelerometer_noise_density: [1, 2]\n");
    EXPECT_EQ(e.key_path(), "accelerometer_noise_density");
    EXPECT_NE(std::string(e.what()).find("expected a number, got a list of 2 items"), std::string::npos) << e.what();
  }
}

// ---------------------------------------------------------------------------------------------
// The fuzz seed corpora: files named valid_* must parse, invalid_* must raise ConfigError (the corpus
// replay only proves the absence of crashes).

template <typename Parse>
void check_seeds(const std::string& target, Parse parse) {
  const fs::path dir = kCorpus / target;
  ASSERT_TRUE(fs::is_directory(dir)) << dir;
  int valid = 0, invalid = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    const std::string text = read_file(entry.path());
    if (name.rfind("valid_", 0) == 0) {
      EXPECT_NO_THROW(parse(text, name)) << name;
      ++valid;
    } else if (name.rfind("invalid_", 0) == 0) {
      EXPECT_THROW(parse(text, name), ConfigError) << name;
      ++invalid;
    }
  }
  EXPECT_GT(valid, 0);
  EXPECT_GT(invalid, 0);
}

TEST(FuzzSeeds, KalibrCamchain) {
  check_seeds("config_kalibr_camchain_fuzz", [](const std::string& t, const std::string& n) { parse_kalibr_camchain(t, n); });
}
TEST(FuzzSeeds, KalibrImu) {
  check_seeds("config_kalibr_imu_fuzz", [](const std::string& t, const std::string& n) { parse_kalibr_imu(t, n); });
}
TEST(FuzzSeeds, EurocSensor) {
  check_seeds("config_euroc_sensor_fuzz", [](const std::string& t, const std::string& n) {
    if (t.find("sensor_type: imu") != std::string::npos) {
      parse_euroc_imu(t, n);
    } else {
      parse_euroc_camera(t, n);
    }
  });
}

}  // namespace
}  // namespace vio::firmware
