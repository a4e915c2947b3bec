#include "vio/drivers/socketcan/can_error_frame.hpp"

#include <linux/can/error.h>

#include <algorithm>

namespace vio::drivers {
namespace {

int severity(hal::CanErrorState s) noexcept {
  switch (s) {
    case hal::CanErrorState::active: return 0;
    case hal::CanErrorState::warning: return 1;
    case hal::CanErrorState::passive: return 2;
    case hal::CanErrorState::bus_off: return 3;
    case hal::CanErrorState::down: return 4;
  }
  return 0;
}

void raise(std::optional<hal::CanErrorState>& cur, hal::CanErrorState s) noexcept {
  if (!cur || severity(s) > severity(*cur)) {
    cur = s;
  }
}

}  // namespace

hal::CanErrorState can_state_from_counters(unsigned tec, unsigned rec) noexcept {
  const unsigned worst = std::max(tec, rec);
  if (worst >= 128U) {  // ISO 11898-1: error passive at a counter > 127
    return hal::CanErrorState::passive;
  }
  if (worst >= 96U) {  // the warning limit controllers signal (SJA1000 EWL default 96)
    return hal::CanErrorState::warning;
  }
  return hal::CanErrorState::active;
}

CanErrorFrameInfo decode_can_error_frame(const can_frame& k) noexcept {
  CanErrorFrameInfo info;
  if ((k.can_id & CAN_ERR_FLAG) == 0U) {
    return info;
  }
  const canid_t cls = k.can_id & CAN_ERR_MASK;
  if ((cls & CAN_ERR_RESTARTED) != 0U) {
    raise(info.state, hal::CanErrorState::active);
  }
  if ((cls & CAN_ERR_CRTL) != 0U) {
    const unsigned c = k.data[1];
    if ((c & CAN_ERR_CRTL_ACTIVE) != 0U) {
      raise(info.state, hal::CanErrorState::active);
    }
    if ((c & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) != 0U) {
      raise(info.state, hal::CanErrorState::warning);
    }
    if ((c & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) != 0U) {
      raise(info.state, hal::CanErrorState::passive);
    }
    info.controller_rx_overflow = (c & CAN_ERR_CRTL_RX_OVERFLOW) != 0U;
  }
#ifdef CAN_ERR_CNT
  // Counters are the ground truth when the driver sends them (data[6] TEC, data[7] REC); a
  // CRTL report in the same frame still wins if it is more severe.
  if ((cls & CAN_ERR_CNT) != 0U) {
    raise(info.state, can_state_from_counters(k.data[6], k.data[7]));
  }
#endif
  if ((cls & CAN_ERR_BUSOFF) != 0U) {
    raise(info.state, hal::CanErrorState::bus_off);
  }
  return info;
}

}  // namespace vio::drivers
