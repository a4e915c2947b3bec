#include "vio/core/camera/equidistant_distortion.hpp"

#include <cmath>
#include <numbers>

namespace vio::core {

EquidistantDistortion::EquidistantDistortion(const std::array<double, 4>& coeffs) : c_(coeffs) {
  // The valid region ends where d theta_d / d theta first reaches zero (the lens model folds back),
  // or at pi/2 (a pinhole projection sees only z > 0). Scan in 1e-4 rad steps, then bisect the bracket.
  constexpr double kStep = 1e-4;
  constexpr double kLimit = std::numbers::pi / 2.0;
  max_theta_ = kLimit;
  double slope = 0.0;
  for (double theta = kStep; theta < kLimit; theta += kStep) {
    theta_distorted(theta, &slope);
    if (!(slope > 0.0)) {
      double lo = theta - kStep, hi = theta;
      for (int i = 0; i < 60; ++i) {
        const double mid = 0.5 * (lo + hi);
        theta_distorted(mid, &slope);
        (slope > 0.0 ? lo : hi) = mid;
      }
      max_theta_ = lo;
      break;
    }
  }
}

}  // namespace vio::core
