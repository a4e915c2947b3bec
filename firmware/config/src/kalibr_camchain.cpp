#include "vio/firmware/kalibr_camchain.hpp"

#include <cmath>
#include <cstdio>

#include "kalibr_nodes.hpp"
#include "yaml_reader.hpp"

namespace vio::firmware {
namespace {

using detail::join_key;

// Kalibr prints T_cn_cnm1 and T_cam_imu from the same estimate, so they agree to rounding; this
// accepts 4-5 decimal hand copies and rejects a chain that belongs to a different calibration.
constexpr double kChainRotationTolerance_rad = 1e-4;
constexpr double kChainTranslationTolerance_m = 1e-4;
constexpr std::size_t kMaxCameras = 16;

constexpr std::string_view kDistortionNames = "radtan, equidistant, none";

bool is_camera_key(const std::string& k) {
  if (k.size() < 4 || k.compare(0, 3, "cam") != 0) return false;
  for (std::size_t i = 3; i < k.size(); ++i) {
    if (k[i] < '0' || k[i] > '9') return false;
  }
  return true;
}

// prefix: key path of the camchain mapping ("" for a file of its own, e.g. "calibration.camchain"
// when it is inline in the board configuration).
KalibrCamera read_camera(const detail::YamlReader& rd, const YAML::Node& root, const std::string& prefix,
                         std::size_t index, const KalibrCamera* previous) {
  const std::string key = "cam" + std::to_string(index);
  const std::string name = join_key(prefix, key);
  const YAML::Node cam = rd.child(root, prefix, key, true);
  if (!rd.is_map(cam)) rd.fail(name, cam, "expected a mapping of camera parameters");

  KalibrCamera out;
  core::CameraCalibration& c = out.calibration;
  c.name = key;

  const std::string model_path = join_key(name, "camera_model");
  const YAML::Node model = rd.child(cam, name, "camera_model", true);
  const std::string model_name = rd.string(model, model_path);
  if (model_name != "pinhole") {
    rd.fail(model_path, model, "unsupported camera_model '" + model_name.substr(0, 40) +
                                   "', expected pinhole (omni, ds, eucm are not implemented)");
  }
  rd.read_pinhole_intrinsics(rd.child(cam, name, "intrinsics", true), join_key(name, "intrinsics"), c);
  c.model = rd.distortion_model(rd.child(cam, name, "distortion_model", true), join_key(name, "distortion_model"),
                                kDistortionNames);
  rd.read_distortion_coeffs(rd.child(cam, name, "distortion_coeffs", c.model != core::CameraModelType::kPinhole),
                            join_key(name, "distortion_coeffs"), c);
  rd.read_resolution(rd.child(cam, name, "resolution", true), join_key(name, "resolution"), c);

  const std::string t_path = join_key(name, "T_cam_imu");
  const YAML::Node t_node = rd.child(cam, name, "T_cam_imu", true);
  const Eigen::Isometry3d T_c_i = rd.rigid_transform(rd.matrix4_rows(t_node, t_path), t_path, t_node);
  c.T_i_c = T_c_i.inverse();

  const YAML::Node shift = rd.child(cam, name, "timeshift_cam_imu", false);
  c.td_s = shift.IsDefined() ? rd.number(shift, join_key(name, "timeshift_cam_imu")) : 0.0;
  if (std::abs(c.td_s) > 1.0) {
    rd.fail(join_key(name, "timeshift_cam_imu"), shift,
            "expected a camera-IMU time shift in seconds of magnitude at most 1 s");
  }
  c.rate_hz = 0.0;  // not part of the Kalibr format

  const YAML::Node topic = rd.child(cam, name, "rostopic", false);
  if (topic.IsDefined()) out.rostopic = rd.string(topic, join_key(name, "rostopic"));

  const YAML::Node chain = rd.child(cam, name, "T_cn_cnm1", false);
  if (chain.IsDefined()) {
    const std::string chain_path = join_key(name, "T_cn_cnm1");
    if (previous == nullptr) rd.fail(chain_path, chain, "cam0 is the chain's reference and has no T_cn_cnm1");
    const Eigen::Isometry3d T_cn_cnm1 = rd.rigid_transform(rd.matrix4_rows(chain, chain_path), chain_path, chain);
    const Eigen::Isometry3d implied = c.T_i_c.inverse() * previous->calibration.T_i_c;
    const Eigen::Isometry3d diff = implied.inverse() * T_cn_cnm1;
    const double angle_rad = Eigen::AngleAxisd(diff.rotation()).angle();
    const double dist_m = diff.translation().norm();
    if (angle_rad > kChainRotationTolerance_rad || dist_m > kChainTranslationTolerance_m) {
      char buf[200];
      std::snprintf(buf, sizeof buf,
                    "disagrees with T_cam_imu of %s and cam%zu by %.3g rad and %.3g m, expected at most %.0e rad "
                    "and %.0e m",
                    key.c_str(), index - 1, angle_rad, dist_m, kChainRotationTolerance_rad,
                    kChainTranslationTolerance_m);
      rd.fail(chain_path, chain, buf);
    }
  }
  return out;
}

}  // namespace

core::StereoRig KalibrCamchain::stereo_rig() const {
  if (cameras.size() < 2) {
    throw ConfigError(source, "cam1", 0,
                      "a stereo rig needs cam0 and cam1, the chain has " + std::to_string(cameras.size()) + " camera");
  }
  return core::StereoRig{cameras[0].calibration, cameras[1].calibration};
}

namespace detail {

KalibrCamchain read_kalibr_camchain(const YamlReader& rd, const YAML::Node& root, const std::string& prefix) {
  if (!rd.is_map(root)) rd.fail(prefix, root, "expected a mapping of cameras cam0, cam1, ...");
  std::size_t camera_keys = 0;
  for (const auto& kv : root) {
    if (kv.first.IsScalar() && is_camera_key(kv.first.Scalar())) ++camera_keys;
  }
  if (camera_keys == 0) rd.fail(join_key(prefix, "cam0"), root, "required key is missing (no camN entries in the camchain)");
  if (camera_keys > kMaxCameras) {
    rd.fail(prefix, root, "expected at most " + std::to_string(kMaxCameras) + " cameras, got " + std::to_string(camera_keys));
  }

  KalibrCamchain chain;
  chain.source = rd.file();
  for (std::size_t i = 0; i < camera_keys; ++i) {
    const std::string key = "cam" + std::to_string(i);
    if (!rd.child(root, prefix, key, false).IsDefined()) {
      rd.fail(join_key(prefix, key), root, "camera keys must run cam0, cam1, ... without gaps; " + key + " is missing");
    }
    chain.cameras.push_back(read_camera(rd, root, prefix, i, i == 0 ? nullptr : &chain.cameras.back()));
  }
  return chain;
}

}  // namespace detail

KalibrCamchain parse_kalibr_camchain(std::string_view yaml_text, const std::string& source_name) {
  const detail::YamlReader rd(source_name);
  return detail::read_kalibr_camchain(rd, rd.load(yaml_text), "");
}

KalibrCamchain load_kalibr_camchain(const std::filesystem::path& file) {
  return parse_kalibr_camchain(detail::read_text_file(file), file.string());
}

}  // namespace vio::firmware
