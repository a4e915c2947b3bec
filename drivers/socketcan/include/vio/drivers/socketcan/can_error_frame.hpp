#pragma once
// Decoding of SocketCAN error frames (linux/can/error.h) into the ISO 11898-1 fault confinement
// state. A controller driver reports state changes as error frames with CAN_ERR_FLAG in can_id:
//   CAN_ERR_BUSOFF            the controller went bus-off (TEC > 255)
//   CAN_ERR_RESTARTED         it was restarted (restart-ms or `ip link set canX type can restart`)
//   CAN_ERR_CRTL + data[1]    CAN_ERR_CRTL_{RX,TX}_WARNING (a counter >= 96),
//                             CAN_ERR_CRTL_{RX,TX}_PASSIVE (>= 128), CAN_ERR_CRTL_ACTIVE (back < 96)
//   CAN_ERR_CNT  + data[6..7] the TX and RX error counters themselves
// Other classes (lost arbitration, protocol violations, missing ACK, transceiver) are counted
// but leave the state as it is.
#include <linux/can.h>

#include <optional>

#include "vio/hal/can_bus.hpp"

namespace vio::drivers {

struct CanErrorFrameInfo {
  // The state the frame reports, or nullopt when it reports no state change.
  std::optional<hal::CanErrorState> state;
  bool controller_rx_overflow = false;  // CAN_ERR_CRTL_RX_OVERFLOW: the controller lost frames
};

// k must carry CAN_ERR_FLAG (otherwise nothing is decoded). When several classes are set the most
// severe state wins (bus-off > passive > warning > active), as a controller reporting bus-off
// together with a restart cannot be trusted to be active.
CanErrorFrameInfo decode_can_error_frame(const can_frame& k) noexcept;

// Fault confinement state from the error counters (ISO 11898-1:2015 12.1.4): bus-off is not
// derivable from a TEC that saturates at 255 in struct can_frame, so the highest is passive.
hal::CanErrorState can_state_from_counters(unsigned tec, unsigned rec) noexcept;

}  // namespace vio::drivers
