#include "vio/tools/sim/wheel_odometry.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "vio/tools/sim/gaussian_rng.hpp"
#include "vio_can.h"

namespace vio::tools {

namespace {
bool unit(const Eigen::Vector3d& v) { return v.allFinite() && std::abs(v.norm() - 1.0) < 1e-6; }
}  // namespace

std::vector<WheelOdometrySample> synthesize_wheel_odometry(const Se3Spline& spline, std::int64_t t_begin_ns,
                                                           std::int64_t t_end_ns, const WheelOdometryConfig& c,
                                                           std::uint64_t seed) {
  if (!(c.rate_hz > 0.0 && std::isfinite(c.rate_hz))) throw std::invalid_argument("wheel odometry: rate_hz must be > 0");
  if (!(c.speed_noise_mps >= 0.0) || !(c.yaw_rate_noise_rps >= 0.0)) {
    throw std::invalid_argument("wheel odometry: speed_noise_mps and yaw_rate_noise_rps must be >= 0");
  }
  if (!std::isfinite(c.scale)) throw std::invalid_argument("wheel odometry: scale must be finite");
  if (!unit(c.forward_i) || !unit(c.up_i) || std::abs(c.forward_i.dot(c.up_i)) > 1e-6 || !c.p_i_v_m.allFinite()) {
    throw std::invalid_argument("wheel odometry: forward_i and up_i must be orthogonal unit vectors, p_i_v_m finite");
  }
  GaussianRng rng(seed);
  const auto period_ns = static_cast<std::int64_t>(std::llround(1e9 / c.rate_hz));
  std::vector<WheelOdometrySample> out;
  for (std::int64_t t = t_begin_ns; t <= t_end_ns; t += period_ns) {
    const BodyState s = spline.evaluate(t);
    // Velocity of the axle point in the body frame: R^T v_w + omega x p (rigid body).
    const Eigen::Vector3d v_i = s.q_w_i.conjugate() * s.v_w_mps + s.omega_i_rps.cross(c.p_i_v_m);
    WheelOdometrySample w;
    w.t_ns = t;
    w.speed_mps = c.scale * c.forward_i.dot(v_i) + c.speed_noise_mps * rng.normal();
    w.yaw_rate_rps = c.up_i.dot(s.omega_i_rps) + c.yaw_rate_noise_rps * rng.normal();
    out.push_back(w);
  }
  return out;
}

void write_wheel_speed_candump(const std::filesystem::path& file, const std::vector<WheelOdometrySample>& samples,
                               const WheelOdometryConfig& c) {
  std::FILE* f = std::fopen(file.c_str(), "w");
  if (f == nullptr) throw std::runtime_error("wheel odometry log '" + file.string() + "': cannot create");
  bool ok = true;
  std::uint8_t counter = 0;
  for (const WheelOdometrySample& s : samples) {
    vio_can_wheel_speed w{};
    w.speed_mps = s.speed_mps;
    w.yaw_rate_rps = s.yaw_rate_rps;
    w.counter = counter++;
    std::uint8_t data[8];
    (void)vio_can_wheel_speed_encode(&w, data);  // a clamped value (beyond +-32 m/s) is what a bus would carry
    const long long sec = s.t_ns / 1'000'000'000, usec = (s.t_ns % 1'000'000'000) / 1000;
    ok = std::fprintf(f, "(%lld.%06lld) %s %03X#%02X%02X%02X%02X%02X%02X%02X%02X\n", sec, usec, c.interface.c_str(),
                      c.base_id + 0x22U, data[0], data[1], data[2], data[3], data[4], data[5], data[6], data[7]) > 0 && ok;
  }
  ok = std::fclose(f) == 0 && ok;
  if (!ok) throw std::runtime_error("wheel odometry log '" + file.string() + "': write failed");
}

}  // namespace vio::tools
