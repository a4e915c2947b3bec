#include "vio/core/estimator/window_state.hpp"

#include "vio/core/imu/so3.hpp"

namespace vio::core {

void state_plus(WindowState& x, const Eigen::Ref<const Vector15d>& delta) {
  x.nav.R_w_i = so3_normalized(x.nav.R_w_i * so3_exp(delta.segment<3>(kRot)));
  x.nav.v_w += delta.segment<3>(kVel);
  x.nav.p_w += delta.segment<3>(kPos);
  x.bias.gyro_rps += delta.segment<3>(kBg);
  x.bias.accel_mps2 += delta.segment<3>(kBa);
}

Vector15d state_minus(const WindowState& x, const WindowState& x0) {
  Vector15d d;
  d.segment<3>(kRot) = so3_log(x0.nav.R_w_i.transpose() * x.nav.R_w_i);
  d.segment<3>(kVel) = x.nav.v_w - x0.nav.v_w;
  d.segment<3>(kPos) = x.nav.p_w - x0.nav.p_w;
  d.segment<3>(kBg) = x.bias.gyro_rps - x0.bias.gyro_rps;
  d.segment<3>(kBa) = x.bias.accel_mps2 - x0.bias.accel_mps2;
  return d;
}

}  // namespace vio::core
