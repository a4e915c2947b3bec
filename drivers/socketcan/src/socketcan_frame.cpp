#include "vio/drivers/socketcan/socketcan_frame.hpp"

#include <algorithm>
#include <cstring>

namespace vio::drivers {

std::optional<KernelCanFrame> to_kernel_frame(const hal::CanFrame& f) noexcept {
  if (!hal::is_valid_can_frame(f)) {
    return std::nullopt;
  }
  KernelCanFrame k;
  k.frame.can_id = f.extended ? (f.id | CAN_EFF_FLAG) : f.id;
  k.frame.len = f.len;
  std::memcpy(k.frame.data, f.data.data(), f.len);
  if (f.fd) {
    k.frame.flags = f.brs ? static_cast<__u8>(CANFD_BRS) : static_cast<__u8>(0);
    k.size = CANFD_MTU;
  } else {
    // struct can_frame: can_dlc (alias len) at the same offset; __pad/__res0/len8_dlc stay 0.
    k.size = CAN_MTU;
  }
  return k;
}

std::optional<hal::CanFrame> from_kernel_frame(const canfd_frame& k, std::size_t size) noexcept {
  if (size != CAN_MTU && size != CANFD_MTU) {
    return std::nullopt;
  }
  if ((k.can_id & (CAN_ERR_FLAG | CAN_RTR_FLAG)) != 0U) {
    return std::nullopt;
  }
  hal::CanFrame f;
  f.fd = size == CANFD_MTU;
  f.extended = (k.can_id & CAN_EFF_FLAG) != 0U;
  f.id = k.can_id & (f.extended ? CAN_EFF_MASK : CAN_SFF_MASK);
  f.brs = f.fd && (k.flags & CANFD_BRS) != 0U;
  if (!hal::is_valid_can_len(k.len, f.fd)) {
    return std::nullopt;
  }
  f.len = k.len;
  std::copy_n(k.data, f.len, f.data.begin());
  return f;
}

}  // namespace vio::drivers
