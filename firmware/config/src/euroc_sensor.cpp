#include "vio/firmware/euroc_sensor.hpp"

#include "yaml_reader.hpp"

namespace vio::firmware {
namespace {

constexpr std::string_view kDistortionNames = "radial-tangential, radtan, equidistant, none";

void check_sensor_type(const detail::YamlReader& rd, const YAML::Node& root, std::string_view expected) {
  const YAML::Node n = rd.child(root, "", "sensor_type", false);
  if (!n.IsDefined()) return;
  const std::string type = rd.string(n, "sensor_type");
  if (type != expected) {
    rd.fail("sensor_type", n, "expected '" + std::string(expected) + "', got '" + type.substr(0, 40) + "'");
  }
}

Eigen::Isometry3d read_T_BS(const detail::YamlReader& rd, const YAML::Node& root) {
  const YAML::Node n = rd.child(root, "", "T_BS", true);
  return rd.rigid_transform(rd.matrix4_rows_cols_data(n, "T_BS"), "T_BS", n);
}

double positive(const detail::YamlReader& rd, const YAML::Node& root, std::string_view key, std::string_view unit) {
  const std::string path(key);
  const YAML::Node n = rd.child(root, "", key, true);
  const double v = rd.number(n, path);
  if (!(v > 0.0)) rd.fail(path, n, "expected a positive value in " + std::string(unit) + ", got " + n.Scalar());
  return v;
}

}  // namespace

EurocCamera parse_euroc_camera(std::string_view yaml_text, const std::string& source_name,
                               const std::string& camera_name) {
  const detail::YamlReader rd(source_name);
  const YAML::Node root = rd.load(yaml_text);
  check_sensor_type(rd, root, "camera");

  EurocCamera out;
  core::CameraCalibration& c = out.calibration;
  c.name = camera_name;
  out.T_B_c = read_T_BS(rd, root);
  c.T_i_c = out.T_B_c;
  c.td_s = 0.0;
  c.rate_hz = positive(rd, root, "rate_hz", "Hz");

  const YAML::Node model = rd.child(root, "", "camera_model", true);
  const std::string model_name = rd.string(model, "camera_model");
  if (model_name != "pinhole") {
    rd.fail("camera_model", model, "unsupported camera_model '" + model_name.substr(0, 40) + "', expected pinhole");
  }
  rd.read_pinhole_intrinsics(rd.child(root, "", "intrinsics", true), "intrinsics", c);
  c.model = rd.distortion_model(rd.child(root, "", "distortion_model", true), "distortion_model", kDistortionNames);
  rd.read_distortion_coeffs(
      rd.child(root, "", "distortion_coefficients", c.model != core::CameraModelType::kPinhole),
      "distortion_coefficients", c);
  rd.read_resolution(rd.child(root, "", "resolution", true), "resolution", c);
  return out;
}

EurocImu parse_euroc_imu(std::string_view yaml_text, const std::string& source_name) {
  const detail::YamlReader rd(source_name);
  const YAML::Node root = rd.load(yaml_text);
  check_sensor_type(rd, root, "imu");

  EurocImu out;
  out.T_B_i = read_T_BS(rd, root);
  out.noise.rate_hz = positive(rd, root, "rate_hz", "Hz");
  out.noise.gyro_noise_density = positive(rd, root, "gyroscope_noise_density", "rad/s/sqrt(Hz)");
  out.noise.gyro_random_walk = positive(rd, root, "gyroscope_random_walk", "rad/s^2/sqrt(Hz)");
  out.noise.accel_noise_density = positive(rd, root, "accelerometer_noise_density", "m/s^2/sqrt(Hz)");
  out.noise.accel_random_walk = positive(rd, root, "accelerometer_random_walk", "m/s^3/sqrt(Hz)");
  return out;
}

EurocCamera load_euroc_camera(const std::filesystem::path& sensor_yaml) {
  return parse_euroc_camera(detail::read_text_file(sensor_yaml), sensor_yaml.string(),
                            sensor_yaml.parent_path().filename().string());
}

EurocImu load_euroc_imu(const std::filesystem::path& sensor_yaml) {
  return parse_euroc_imu(detail::read_text_file(sensor_yaml), sensor_yaml.string());
}

EurocRig load_euroc_rig(const std::filesystem::path& mav0_dir) {
  const EurocImu imu = load_euroc_imu(mav0_dir / "imu0" / "sensor.yaml");
  EurocCamera cam0 = load_euroc_camera(mav0_dir / "cam0" / "sensor.yaml");
  EurocCamera cam1 = load_euroc_camera(mav0_dir / "cam1" / "sensor.yaml");
  const Eigen::Isometry3d T_i_B = imu.T_B_i.inverse();
  cam0.calibration.T_i_c = T_i_B * cam0.T_B_c;
  cam1.calibration.T_i_c = T_i_B * cam1.T_B_c;
  return EurocRig{core::StereoRig{cam0.calibration, cam1.calibration}, imu.noise};
}

}  // namespace vio::firmware
