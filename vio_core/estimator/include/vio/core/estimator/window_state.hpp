#pragma once
// The estimated state of one frame of the sliding window: navigation state and IMU biases, with the
// 15-dimensional tangent space the whole smoother shares (nav_state.hpp layout):
//   [dphi (kRot), dv (kVel), dp (kPos), dbg (kBg), dba (kBa)]
//   R <- R Exp(dphi), v <- v + dv, p <- p + dp, bg <- bg + dbg, ba <- ba + dba.
#include <Eigen/Core>

#include "vio/core/imu/imu_bias.hpp"
#include "vio/core/imu/nav_state.hpp"

namespace vio::core {

inline constexpr int kStateDim = 15;
using Vector15d = Eigen::Matrix<double, kStateDim, 1>;

struct WindowState {
  NavState nav;
  ImuBias bias;
};

// x [+] delta.
void state_plus(WindowState& x, const Eigen::Ref<const Vector15d>& delta);
// The delta with x0 [+] delta == x (rotation part Log(R0^T R)).
Vector15d state_minus(const WindowState& x, const WindowState& x0);

}  // namespace vio::core
