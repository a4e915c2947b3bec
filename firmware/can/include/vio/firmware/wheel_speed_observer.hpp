#pragma once
// What the CAN receive thread hands on from each VIO_WheelSpeed frame (base+0x22, vio.dbc), for an
// estimator input (a wheel-speed factor). InboundCanReceiver calls the observer on its own thread
// (vio-can-rx), so an implementation must be real-time safe and hand the sample over to its own
// thread without locking (e.g. an SPSC ring).
#include <cstdint>

namespace vio::firmware {

struct WheelSpeedSample {
  std::int64_t t_ns = 0;      // reception time of the frame (the bus's stamp: CLOCK_MONOTONIC live)
  double speed_mps = 0.0;     // along the vehicle's forward axis, positive forward (NaN: the sender's invalid value)
  double yaw_rate_rps = 0.0;  // counter-clockwise seen from above positive
};

class WheelSpeedObserver {
 public:
  virtual ~WheelSpeedObserver() = default;
  virtual void on_wheel_speed(const WheelSpeedSample& sample) noexcept = 0;
};

}  // namespace vio::firmware
