#include "vio/firmware/kalibr_imu.hpp"

#include "kalibr_nodes.hpp"
#include "yaml_reader.hpp"

namespace vio::firmware {
namespace {

using detail::join_key;

double positive(const detail::YamlReader& rd, const YAML::Node& map, const std::string& map_path,
                std::string_view key, std::string_view unit) {
  const std::string path = detail::join_key(map_path, key);
  const YAML::Node n = rd.child(map, map_path, key, true);
  const double v = rd.number(n, path);
  if (!(v > 0.0)) rd.fail(path, n, "expected a positive value in " + std::string(unit) + ", got " + n.Scalar());
  return v;
}

}  // namespace

namespace detail {

KalibrImu read_kalibr_imu(const YamlReader& rd, const YAML::Node& root, const std::string& prefix) {
  if (!rd.is_map(root)) rd.fail(prefix, root, "expected a mapping of IMU noise parameters");
  // imu-camchain output nests the parameters under imu0; the calibration input file is flat.
  const YAML::Node nested = rd.child(root, prefix, "imu0", false);
  const bool is_nested = nested.IsDefined();
  if (is_nested && !rd.is_map(nested)) rd.fail(join_key(prefix, "imu0"), nested, "expected a mapping of IMU parameters");
  const YAML::Node imu = is_nested ? nested : root;
  const std::string path = is_nested ? join_key(prefix, "imu0") : prefix;

  KalibrImu out;
  out.noise.accel_noise_density = positive(rd, imu, path, "accelerometer_noise_density", "m/s^2/sqrt(Hz)");
  out.noise.accel_random_walk = positive(rd, imu, path, "accelerometer_random_walk", "m/s^3/sqrt(Hz)");
  out.noise.gyro_noise_density = positive(rd, imu, path, "gyroscope_noise_density", "rad/s/sqrt(Hz)");
  out.noise.gyro_random_walk = positive(rd, imu, path, "gyroscope_random_walk", "rad/s^2/sqrt(Hz)");
  out.noise.rate_hz = positive(rd, imu, path, "update_rate", "Hz");
  const YAML::Node topic = rd.child(imu, path, "rostopic", false);
  if (topic.IsDefined()) out.rostopic = rd.string(topic, join_key(path, "rostopic"));
  return out;
}

}  // namespace detail

KalibrImu parse_kalibr_imu(std::string_view yaml_text, const std::string& source_name) {
  const detail::YamlReader rd(source_name);
  return detail::read_kalibr_imu(rd, rd.load(yaml_text), "");
}

KalibrImu load_kalibr_imu(const std::filesystem::path& file) {
  return parse_kalibr_imu(detail::read_text_file(file), file.string());
}

}  // namespace vio::firmware
