#pragma once
// ImuRestCheck: the plausibility self-test at rest run over the first samples after start: the
// mean specific force has the magnitude of gravity and the mean rate is small. It catches a dead
// or stuck sensor, a wrong full-scale (|a| off by 2^n) or a gyro with a gross bias. It is not the
// chip's own self-test (DS-000347 section 11: excitation on/off compared with factory codes) and
// it assumes the board is still while it runs; the driver reports it and goes on either way.
#include <array>
#include <cstdint>

#include "vio/hal/imu.hpp"

namespace vio::drivers {

enum class RestCheckResult : std::uint8_t { pending, passed, failed, disabled };

struct RestCheckReport {
  RestCheckResult result = RestCheckResult::pending;
  double accel_norm_mps2 = 0.0;  // |mean accel|
  double gyro_norm_rps = 0.0;    // |mean gyro|
  std::uint32_t samples = 0;
};

class ImuRestCheck {
 public:
  // samples 0: disabled.
  ImuRestCheck(std::uint32_t samples, double accel_tol_mps2, double gyro_max_rps) noexcept
      : want_(samples), accel_tol_(accel_tol_mps2), gyro_max_(gyro_max_rps) {
    restart();
  }
  void restart() noexcept;
  void add(const hal::ImuSample& s) noexcept;
  [[nodiscard]] const RestCheckReport& report() const noexcept { return report_; }

 private:
  std::uint32_t want_;
  double accel_tol_, gyro_max_;
  std::array<double, 3> sum_a_{}, sum_g_{};
  RestCheckReport report_;
};

[[nodiscard]] constexpr const char* to_string(RestCheckResult r) noexcept {
  switch (r) {
    case RestCheckResult::pending: return "pending";
    case RestCheckResult::passed: return "passed";
    case RestCheckResult::failed: return "failed";
    case RestCheckResult::disabled: return "disabled";
  }
  return "unknown";
}

}  // namespace vio::drivers
