#pragma once
// The trajectory of a wheeled ground robot for the smoother's tests (estimator_scenario.hpp with
// ScenarioOptions::ground_vehicle): flat floor, the body's forward axis x along the axle point's
// velocity (no sideslip at the axle, the non-holonomic model exactly), up z. It drives a stadium:
// a straight of straight_s seconds, a 180-degree left turn of turn_s seconds, a straight back, a turn,
// and so on, at a speed that varies gently around speed_mps. The turns' yaw rate is a raised cosine
// (pi / turn_s (1 - cos(2 pi tau / turn_s)), integrating to pi), so the yaw rate and the IMU's
// velocity through its lever arm are smooth. The IMU sits at -p_i_v_m from the axle point (p_i_v_m:
// the axle from the IMU, body frame).
// Heading, speed and their derivatives are closed-form; the axle position is integrated once at
// construction (Simpson on a 1 ms grid, error far below a micrometre) and Hermite-interpolated with
// the exact velocity in between.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace vio::core::test {

struct GroundVehiclePathOptions {
  double speed_mps = 1.0;
  double speed_variation = 0.1;    // relative amplitude of the speed's sinusoid
  double speed_period_s = 9.0;
  double straight_s = 4.0;
  double turn_s = 3.0;
  double axle_height_m = 0.3;
  Eigen::Vector3d p_i_v_m{-0.15, 0.0, -0.1};  // the IMU 15 cm ahead of and 10 cm above the axle
  double duration_s = 40.0;        // the path is defined on [0, duration_s]
};

class GroundVehiclePath {
 public:
  explicit GroundVehiclePath(const GroundVehiclePathOptions& o = {}) : o_(o) {
    const auto n = static_cast<std::size_t>(std::ceil(o.duration_s / kStepS)) + 2;
    axle_.resize(n);
    // Start on the lower straight, so the stadium is about centred on the origin.
    axle_[0] = Eigen::Vector3d(-0.5 * o.speed_mps * o.straight_s, -o.speed_mps * o.turn_s / M_PI, o.axle_height_m);
    for (std::size_t k = 0; k + 1 < n; ++k) {
      const double t = static_cast<double>(k) * kStepS;
      axle_[k + 1] =
          axle_[k] + kStepS / 6.0 * (axle_velocity(t) + 4.0 * axle_velocity(t + 0.5 * kStepS) + axle_velocity(t + kStepS));
    }
  }

  const GroundVehiclePathOptions& options() const { return o_; }

  // Forward speed of the axle point (what the wheels measure).
  double speed(double t) const {
    return o_.speed_mps * (1.0 + o_.speed_variation * std::sin(2.0 * M_PI * t / o_.speed_period_s));
  }
  double speed_rate(double t) const {
    const double w = 2.0 * M_PI / o_.speed_period_s;
    return o_.speed_mps * o_.speed_variation * w * std::cos(w * t);
  }
  double yaw(double t) const {
    const double period = o_.straight_s + o_.turn_s;
    const double turns = std::floor(t / period);
    const double tau = t - turns * period - o_.straight_s;  // time into the current turn (< 0: straight)
    double yaw = turns * M_PI;
    if (tau > 0.0) yaw += M_PI / o_.turn_s * (tau - o_.turn_s / (2.0 * M_PI) * std::sin(2.0 * M_PI * tau / o_.turn_s));
    return yaw;
  }
  double yaw_rate(double t) const {
    const double tau = turn_time(t);
    return tau > 0.0 ? M_PI / o_.turn_s * (1.0 - std::cos(2.0 * M_PI * tau / o_.turn_s)) : 0.0;
  }
  double yaw_accel(double t) const {
    const double tau = turn_time(t);
    return tau > 0.0 ? 2.0 * M_PI * M_PI / (o_.turn_s * o_.turn_s) * std::sin(2.0 * M_PI * tau / o_.turn_s) : 0.0;
  }

  Eigen::Matrix3d rotation(double t) const { return Eigen::AngleAxisd(yaw(t), Eigen::Vector3d::UnitZ()).toRotationMatrix(); }
  Eigen::Vector3d axle_velocity(double t) const {
    const double y = yaw(t);
    return speed(t) * Eigen::Vector3d(std::cos(y), std::sin(y), 0.0);
  }
  Eigen::Vector3d axle_acceleration(double t) const {
    const double y = yaw(t);
    const Eigen::Vector3d f(std::cos(y), std::sin(y), 0.0), l(-std::sin(y), std::cos(y), 0.0);
    return speed_rate(t) * f + speed(t) * yaw_rate(t) * l;
  }
  Eigen::Vector3d axle_position(double t) const {
    const double u = std::clamp(t, 0.0, o_.duration_s) / kStepS;
    const auto k = std::min(static_cast<std::size_t>(u), axle_.size() - 2);
    const double s = u - static_cast<double>(k);
    const double t0 = static_cast<double>(k) * kStepS;
    // Cubic Hermite on [t0, t0 + h] with the exact end velocities.
    const double h00 = 2 * s * s * s - 3 * s * s + 1, h10 = s * s * s - 2 * s * s + s, h01 = -2 * s * s * s + 3 * s * s,
                 h11 = s * s * s - s * s;
    return h00 * axle_[k] + h10 * kStepS * axle_velocity(t0) + h01 * axle_[k + 1] + h11 * kStepS * axle_velocity(t0 + kStepS);
  }

  // The IMU (body origin) at -p_i_v_m from the axle: p = p_axle - R p_i_v, with body rate w = yaw_rate z.
  Eigen::Vector3d position(double t) const { return axle_position(t) - rotation(t) * o_.p_i_v_m; }
  Eigen::Vector3d velocity(double t) const {
    const Eigen::Vector3d w(0.0, 0.0, yaw_rate(t));
    return axle_velocity(t) - rotation(t) * w.cross(o_.p_i_v_m);
  }
  Eigen::Vector3d acceleration(double t) const {
    const Eigen::Vector3d w(0.0, 0.0, yaw_rate(t)), dw(0.0, 0.0, yaw_accel(t));
    return axle_acceleration(t) - rotation(t) * (w.cross(w.cross(o_.p_i_v_m)) + dw.cross(o_.p_i_v_m));
  }

 private:
  static constexpr double kStepS = 1e-3;
  double turn_time(double t) const {
    const double period = o_.straight_s + o_.turn_s;
    return t - std::floor(t / period) * period - o_.straight_s;
  }

  GroundVehiclePathOptions o_;
  std::vector<Eigen::Vector3d> axle_;
};

}  // namespace vio::core::test
