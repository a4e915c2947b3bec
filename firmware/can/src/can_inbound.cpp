#include "vio/firmware/can_inbound.hpp"

#include <array>

namespace vio::firmware {

InboundResult decode_inbound(const hal::CanFrame& f, std::uint32_t base_id, InboundMessage& out) noexcept {
  if (f.extended) return InboundResult::not_ours;
  const bool command = f.id == base_id + VIO_CAN_OFFSET_COMMAND;
  const bool wheel = f.id == base_id + VIO_CAN_OFFSET_WHEEL_SPEED;
  if (!command && !wheel) return InboundResult::not_ours;
  out = InboundMessage{};
  out.kind = command ? InboundKind::command : InboundKind::wheel_speed;
  // Only the payload bytes the frame really carries count; the rest reads as zero.
  std::array<std::uint8_t, 8> data{};
  const std::size_t len = f.len < data.size() ? f.len : data.size();
  for (std::size_t k = 0; k < len; ++k) data[k] = f.data[k];
  const std::size_t min_len = command ? VIO_CAN_COMMAND_MIN_LEN : VIO_CAN_WHEEL_SPEED_MIN_LEN;
  if (command) {
    vio_can_command_decode(data.data(), &out.command);
  } else {
    vio_can_wheel_speed_decode(data.data(), &out.wheel_speed);
  }
  if (f.fd || f.len < min_len) return InboundResult::malformed;
  return InboundResult::ok;
}

hal::CanFrame make_command_ack(std::uint32_t base_id, std::uint8_t command, std::uint8_t token,
                               vio_can_command_result result) noexcept {
  hal::CanFrame f;
  f.id = base_id + VIO_CAN_OFFSET_COMMAND_ACK;
  f.len = VIO_CAN_CLASSIC_LEN;
  const vio_can_command_ack ack{command, token, static_cast<std::uint8_t>(result)};
  vio_can_command_ack_encode(&ack, f.data.data());
  return f;
}

}  // namespace vio::firmware
