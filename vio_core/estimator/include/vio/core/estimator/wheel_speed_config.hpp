#pragma once
// Configuration of the wheel-speed factor (wheel_speed_factor.hpp); plain data, so the firmware's
// configuration can hold it without the estimator's headers.
//
// The factor measures the forward speed of the same axle point the non-holonomic factor constrains:
// it takes the direction NonHolonomicConfig::forward_i and the lever arm NonHolonomicConfig::p_i_v_m
// from SmootherConfig::non_holonomic, whether that factor is enabled or not. It works alone (one
// forward row per state, for a robot whose wheels slip sideways in turns, e.g. skid steering, where
// the lateral constraint would be wrong) or together with the non-holonomic rows (the full axle
// velocity then is measured).
namespace vio::core {

struct WheelSpeedConfig {
  bool enabled = false;
  // Standard deviation of the forward speed at a state's time: the encoder's quantisation and slip,
  // plus the interpolation between two measurements.
  double sigma_mps = 0.05;
  // Two consecutive measurements farther apart than this are not interpolated (the states between
  // them get no wheel-speed factor); beyond the oldest or newest measurement its value is held for
  // at most half of it (wheel_speed_buffer.hpp).
  double max_gap_s = 0.1;
  // Metres per reported m/s: the wheel-radius calibration (measured speed = scale * reported).
  double scale = 1.0;
};

}  // namespace vio::core
