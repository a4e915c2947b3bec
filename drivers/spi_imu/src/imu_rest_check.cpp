#include "vio/drivers/spi_imu/imu_rest_check.hpp"

#include <cmath>

namespace vio::drivers {

namespace {
constexpr double kStandardGravity = 9.80665;
double norm(const std::array<double, 3>& v, double scale) noexcept {
  return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) * scale;
}
}  // namespace

void ImuRestCheck::restart() noexcept {
  sum_a_ = {};
  sum_g_ = {};
  report_ = {};
  report_.result = want_ == 0 ? RestCheckResult::disabled : RestCheckResult::pending;
}

void ImuRestCheck::add(const hal::ImuSample& s) noexcept {
  if (report_.result != RestCheckResult::pending) return;
  for (std::size_t k = 0; k < 3; ++k) {
    sum_a_[k] += s.accel_mps2[k];
    sum_g_[k] += s.gyro_rps[k];
  }
  ++report_.samples;
  if (report_.samples < want_) return;
  const double inv = 1.0 / static_cast<double>(report_.samples);
  report_.accel_norm_mps2 = norm(sum_a_, inv);
  report_.gyro_norm_rps = norm(sum_g_, inv);
  const bool ok = std::abs(report_.accel_norm_mps2 - kStandardGravity) <= accel_tol_ && report_.gyro_norm_rps <= gyro_max_;
  report_.result = ok ? RestCheckResult::passed : RestCheckResult::failed;
}

}  // namespace vio::drivers
