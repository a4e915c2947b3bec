#pragma once
// A synthetic visual-inertial scenario for the smoother's tests: a body circling inside a cylinder
// of landmarks, facing along its velocity with gentle roll/pitch/heave, an IMU with white noise and
// constant biases, and a forward-looking pinhole camera whose "front end" is exact projection plus
// Gaussian pixel noise (ids start when a point enters the view and end when it leaves, as a KLT
// tracker's do). Everything is deterministic for a seed.
// With ScenarioOptions::ground_vehicle the body is a wheeled robot on a flat floor instead
// (ground_vehicle_path.hpp), with the same walls, IMU and camera.
#include <cmath>
#include <cstdint>
#include <optional>
#include <random>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "vio/core/camera/camera_calibration.hpp"
#include "vio/core/camera/imu_noise.hpp"
#include "vio/core/estimator/window_state.hpp"
#include "vio/core/frontend/tracked_frame.hpp"
#include "vio/core/imu/imu_measurement.hpp"
#include "vio/core/imu/nav_state.hpp"
#include "vio/core/imu/so3.hpp"
#include "ground_vehicle_path.hpp"

namespace vio::core::test {

struct ScenarioOptions {
  double radius_m = 3.0;
  double omega_rps = 0.4;        // angular rate around the circle
  double wall_radius_m = 8.0;
  int landmarks = 1500;
  double pixel_sigma = 0.5;
  bool imu_noise = true;
  Eigen::Vector3d gyro_bias{0.002, -0.003, 0.001};
  Eigen::Vector3d accel_bias{0.05, -0.03, 0.04};
  std::size_t max_features = 150;
  bool stereo = false;
  unsigned seed = 7;
  // Camera stamps are late by -td: a frame taken at t is stamped t - td (t_imu = t_cam + td).
  double camera_time_offset_s = 0.0;
  // A wheeled robot driving a stadium on the floor instead of the circle above (radius_m, omega_rps
  // unused); times must lie in [0, ground.duration_s].
  bool ground_vehicle = false;
  GroundVehiclePathOptions ground;
};

class Scenario {
 public:
  explicit Scenario(const ScenarioOptions& o = {}) : o_(o), rng_(o.seed) {
    if (o.ground_vehicle) ground_.emplace(o.ground);
    cam0_.name = "cam0";
    cam0_.model = CameraModelType::kPinhole;
    cam0_.width_px = 640;
    cam0_.height_px = 480;
    cam0_.fx_px = cam0_.fy_px = 400.0;
    cam0_.cx_px = 320.0;
    cam0_.cy_px = 240.0;
    Eigen::Matrix3d R_i_c;
    R_i_c << 0, 0, 1, -1, 0, 0, 0, -1, 0;  // camera z = body x (forward)
    cam0_.T_i_c = Eigen::Isometry3d::Identity();
    cam0_.T_i_c.linear() = R_i_c;
    cam0_.T_i_c.translation() = Eigen::Vector3d(0.05, 0.0, 0.02);
    cam1_ = cam0_;
    cam1_.name = "cam1";
    cam1_.T_i_c.translation() = Eigen::Vector3d(0.05, -0.11, 0.02);  // 11 cm to the right
    noise_.gyro_noise_density = 1.7e-4;
    noise_.accel_noise_density = 2.0e-3;
    noise_.gyro_random_walk = 1.9e-5;
    noise_.accel_random_walk = 3.0e-3;
    noise_.rate_hz = 200.0;
    std::uniform_real_distribution<double> ang(0.0, 2.0 * M_PI), z(-2.0, 4.0);
    for (int k = 0; k < o.landmarks; ++k) {
      const double a = ang(rng_);
      points_.emplace_back(o.wall_radius_m * std::cos(a), o.wall_radius_m * std::sin(a), z(rng_));
    }
    track_id_.assign(points_.size(), 0);
    track_len_.assign(points_.size(), 0);
  }

  const CameraCalibration& cam0() const { return cam0_; }
  const CameraCalibration& cam1() const { return cam1_; }
  const ImuNoise& noise() const { return noise_; }
  const ScenarioOptions& options() const { return o_; }
  // The ground vehicle's path (ground_vehicle only).
  const GroundVehiclePath& ground() const { return *ground_; }

  Eigen::Vector3d position(double t) const {
    if (ground_) return ground_->position(t);
    const double w = o_.omega_rps;
    return {o_.radius_m * std::cos(w * t), o_.radius_m * std::sin(w * t), 1.0 + 0.3 * std::sin(1.3 * t)};
  }
  Eigen::Vector3d velocity(double t) const {
    if (ground_) return ground_->velocity(t);
    const double w = o_.omega_rps;
    return {-o_.radius_m * w * std::sin(w * t), o_.radius_m * w * std::cos(w * t), 0.39 * std::cos(1.3 * t)};
  }
  Eigen::Vector3d acceleration(double t) const {
    if (ground_) return ground_->acceleration(t);
    const double w = o_.omega_rps;
    return {-o_.radius_m * w * w * std::cos(w * t), -o_.radius_m * w * w * std::sin(w * t), -0.507 * std::sin(1.3 * t)};
  }
  Eigen::Matrix3d rotation(double t) const {
    if (ground_) return ground_->rotation(t);
    const double yaw = o_.omega_rps * t + M_PI / 2.0;
    return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(0.1 * std::sin(0.9 * t), Eigen::Vector3d::UnitY()) *
            Eigen::AngleAxisd(0.08 * std::sin(1.7 * t), Eigen::Vector3d::UnitX()))
        .toRotationMatrix();
  }
  Eigen::Vector3d body_rate(double t) const {
    const double h = 1e-5;
    return so3_log(rotation(t - h).transpose() * rotation(t + h)) / (2.0 * h);
  }

  WindowState truth(int64_t t_ns) const {
    const double t = static_cast<double>(t_ns) * 1e-9;
    WindowState x;
    x.nav.t_ns = t_ns;
    x.nav.R_w_i = rotation(t);
    x.nav.p_w = position(t);
    x.nav.v_w = velocity(t);
    x.bias.gyro_rps = o_.gyro_bias;
    x.bias.accel_mps2 = o_.accel_bias;
    return x;
  }

  ImuMeasurement imu(int64_t t_ns) {
    const double t = static_cast<double>(t_ns) * 1e-9;
    const Eigen::Matrix3d R = rotation(t);
    ImuMeasurement m;
    m.t_ns = t_ns;
    m.gyro_rps = body_rate(t) + o_.gyro_bias;
    m.accel_mps2 = R.transpose() * (acceleration(t) - standard_gravity_w()) + o_.accel_bias;
    if (o_.imu_noise) {
      const double sg = noise_.gyro_noise_density * std::sqrt(noise_.rate_hz);
      const double sa = noise_.accel_noise_density * std::sqrt(noise_.rate_hz);
      for (int k = 0; k < 3; ++k) {
        m.gyro_rps[k] += sg * gauss_(rng_);
        m.accel_mps2[k] += sa * gauss_(rng_);
      }
    }
    return m;
  }

  // The tracked frame taken at t_ns (IMU clock), stamped on the camera clock (t_ns - td).
  TrackedFrame frame(int64_t t_ns) {
    const WindowState x = truth(t_ns);
    TrackedFrame f;
    f.t_ns = t_ns - static_cast<int64_t>(std::llround(o_.camera_time_offset_s * 1e9));
    const Eigen::Isometry3d T_w_i = [&] {
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.linear() = x.nav.R_w_i;
      T.translation() = x.nav.p_w;
      return T;
    }();
    const Eigen::Isometry3d T_c0_w = (T_w_i * cam0_.T_i_c).inverse();
    const Eigen::Isometry3d T_c1_w = (T_w_i * cam1_.T_i_c).inverse();
    const double s = o_.pixel_sigma;
    for (std::size_t k = 0; k < points_.size(); ++k) {
      Eigen::Vector2d xy;
      if (f.features.size() >= o_.max_features || !visible(T_c0_w * points_[k], xy)) {
        track_id_[k] = 0;  // track ends (left the view, or the tracker had no room)
        continue;
      }
      if (track_id_[k] == 0) {
        track_id_[k] = next_id_++;
        track_len_[k] = 0;
      }
      TrackedFeature tf;
      tf.id = track_id_[k];
      tf.track_length = ++track_len_[k];
      tf.xy = xy + Eigen::Vector2d(s * gauss_(rng_) / cam0_.fx_px, s * gauss_(rng_) / cam0_.fy_px);
      tf.uv_px = Eigen::Vector2d(cam0_.fx_px * tf.xy.x() + cam0_.cx_px, cam0_.fy_px * tf.xy.y() + cam0_.cy_px);
      tf.bearing_c = Eigen::Vector3d(tf.xy.x(), tf.xy.y(), 1.0).normalized();
      Eigen::Vector2d xy1;
      if (o_.stereo && visible(T_c1_w * points_[k], xy1)) {
        tf.right.valid = true;
        tf.right.xy = xy1 + Eigen::Vector2d(s * gauss_(rng_) / cam1_.fx_px, s * gauss_(rng_) / cam1_.fy_px);
      }
      f.features.push_back(tf);
    }
    return f;
  }

 private:
  bool visible(const Eigen::Vector3d& p_c, Eigen::Vector2d& xy) const {
    if (p_c.z() < 0.3) return false;
    xy = p_c.head<2>() / p_c.z();
    const double u = cam0_.fx_px * xy.x() + cam0_.cx_px, v = cam0_.fy_px * xy.y() + cam0_.cy_px;
    return u >= 5 && v >= 5 && u < cam0_.width_px - 5 && v < cam0_.height_px - 5;
  }

  ScenarioOptions o_;
  std::optional<GroundVehiclePath> ground_;
  std::mt19937 rng_;
  std::normal_distribution<double> gauss_{0.0, 1.0};
  CameraCalibration cam0_, cam1_;
  ImuNoise noise_;
  std::vector<Eigen::Vector3d> points_;
  std::vector<uint64_t> track_id_;
  std::vector<int> track_len_;
  uint64_t next_id_ = 1;
};

// Initial covariance for a start from the true state: the gauge (position, yaw) tight, the rest as
// an IMU-only start would know it.
inline Matrix15d scenario_initial_covariance() {
  Matrix15d P = Matrix15d::Zero();
  for (int k = 0; k < 3; ++k) {
    P(kRot + k, kRot + k) = k == 2 ? 1e-6 : 1e-4;  // body-frame angles; yaw-ish tight
    P(kVel + k, kVel + k) = 0.05 * 0.05;
    P(kPos + k, kPos + k) = 1e-6;
    P(kBg + k, kBg + k) = 0.01 * 0.01;
    P(kBa + k, kBa + k) = 0.1 * 0.1;
  }
  return P;
}

}  // namespace vio::core::test
