#pragma once
// hal::CanFrame <-> the kernel's struct can_frame / struct canfd_frame (linux/can.h).
//
// The kernel tells classic from FD frames by the size written or read: CAN_MTU (16 bytes) for
// struct can_frame, CANFD_MTU (72) for struct canfd_frame (Documentation/networking/can.rst,
// "RAW socket option CAN_RAW_FD_FRAMES"). Both structs share the layout of can_id and len, so one
// canfd_frame-sized buffer holds either.
#include <linux/can.h>

#include <cstddef>
#include <optional>

#include "vio/hal/can_bus.hpp"

namespace vio::drivers {

// Kernel frame plus the number of bytes to write (CAN_MTU or CANFD_MTU).
struct KernelCanFrame {
  canfd_frame frame{};
  std::size_t size = 0;
};

// nullopt when f fails hal::is_valid_can_frame(). Classic frames become a can_frame (CAN_MTU); FD
// frames a canfd_frame (CANFD_MTU) with CANFD_BRS as asked. CANFD_FDF is left to the kernel
// (since CAN XL, Linux 6.2, it marks every FD frame itself; 6.1 passes the flags through as given,
// and tools such as candump print them).
std::optional<KernelCanFrame> to_kernel_frame(const hal::CanFrame& f) noexcept;

// A received data frame of `size` bytes (CAN_MTU or CANFD_MTU) -> hal::CanFrame (t_ns left 0).
// nullopt for anything the HAL cannot represent: error frames (CAN_ERR_FLAG; decode those with
// decode_can_error_frame()), remote frames (CAN_RTR_FLAG), a size other than the two MTUs, or a
// length that is not a valid DLC length for its kind (a malformed FD frame from another sender).
std::optional<hal::CanFrame> from_kernel_frame(const canfd_frame& k, std::size_t size) noexcept;

}  // namespace vio::drivers
