#include "vio/core/camera/radtan_distortion.hpp"

#include <cmath>
#include <limits>

namespace vio::core {

RadtanDistortion::RadtanDistortion(const std::array<double, 4>& coeffs) : c_(coeffs) {
  // d/dr [r (1 + k1 r^2 + k2 r^4)] = 1 + 3 k1 u + 5 k2 u^2 with u = r^2. The valid region ends at
  // the smallest positive root u of that quadratic (none: valid everywhere).
  const double a = 5.0 * c_[1], b = 3.0 * c_[0], c = 1.0;
  double u_min = std::numeric_limits<double>::infinity();
  if (std::abs(a) < 1e-300) {
    if (b < 0.0) u_min = -c / b;
  } else {
    const double disc = b * b - 4.0 * a * c;
    if (disc >= 0.0) {
      const double sq = std::sqrt(disc);
      for (const double u : {(-b - sq) / (2.0 * a), (-b + sq) / (2.0 * a)}) {
        if (u > 0.0 && u < u_min) u_min = u;
      }
    }
  }
  max_r2_ = u_min;
}

double RadtanDistortion::max_valid_radius() const { return std::sqrt(max_r2_); }

}  // namespace vio::core
