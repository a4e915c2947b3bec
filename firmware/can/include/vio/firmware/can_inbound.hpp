#pragma once
// The frames the VIO unit receives (VIO_Command, VIO_WheelSpeed) and the acknowledgement it sends
// (VIO_CommandAck), decoded with vio_can.h. Real-time safe: no allocation, no I/O.
#include <cstdint>

#include "vio/hal/can_bus.hpp"
#include "vio_can.h"

namespace vio::firmware {

enum class InboundKind : std::uint8_t { command, wheel_speed };

enum class InboundResult : std::uint8_t {
  not_ours,   // another identifier (or a 29-bit one): not for us, ignore
  ok,         // decoded into the message
  malformed,  // our identifier but the frame cannot be read: too short, or CAN FD
};

struct InboundMessage {
  InboundKind kind = InboundKind::command;
  vio_can_command command{};          // valid when kind == command
  vio_can_wheel_speed wheel_speed{};  // valid when kind == wheel_speed
};

// Decodes f if it is one of ours for the given identifier base. A malformed frame still sets
// out.kind, so the caller can answer a malformed VIO_Command with VIO_CAN_RESULT_MALFORMED (with
// the token if the frame had one byte of payload past the command, else 0).
[[nodiscard]] InboundResult decode_inbound(const hal::CanFrame& f, std::uint32_t base_id,
                                           InboundMessage& out) noexcept;

// The VIO_CommandAck frame (classic, DLC 8) answering a command.
[[nodiscard]] hal::CanFrame make_command_ack(std::uint32_t base_id, std::uint8_t command, std::uint8_t token,
                                             vio_can_command_result result) noexcept;

}  // namespace vio::firmware
