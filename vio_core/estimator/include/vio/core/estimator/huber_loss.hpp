#pragma once
// Huber's loss on a squared residual norm s (whitened): rho(s) = s below k^2, 2 k sqrt(s) - k^2
// above; the IRLS weight is rho'(s) (Triggs et al., "Bundle adjustment - a modern synthesis", 2000,
// section 3.3). A residual's cost is 1/2 rho(|r|^2).
#include <cmath>

namespace vio::core {

inline double huber_cost(double s, double k) { return s <= k * k ? s : 2.0 * k * std::sqrt(s) - k * k; }
inline double huber_weight(double s, double k) { return s <= k * k ? 1.0 : k / std::sqrt(s); }

}  // namespace vio::core
