// Fuzz entry for the CAN decoders (vio_can.h and decode_inbound): arbitrary 8 / 64-byte payloads.
// Byte 0 picks the message, the rest is the payload. Beyond "no crash, no UB", every decoded value
// re-encodes to the same signal bits (decode and encode are inverse on the wire: NaN <-> invalid
// pattern, no rounding drift), except the orientation, which the encoder normalises.
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <utility>

#include "vio/firmware/can_inbound.hpp"
#include "vio_can.h"

namespace {

using Span = std::pair<unsigned, unsigned>;  // start bit, length

template <std::size_t N, std::size_t M>
void require_same_bits(const std::array<std::uint8_t, N>& a, const std::uint8_t* b, const std::array<Span, M>& signals) {
  for (const auto& [start, len] : signals) {
    if (vio_can_get_u(a.data(), start, len) != vio_can_get_u(b, start, len)) std::abort();
  }
}

void require_unit_or_nan(double v) {
  if (!std::isnan(v) && !(v >= -1.0 && v <= 1.0)) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  std::array<std::uint8_t, 64> in{};
  std::memcpy(in.data(), data + 1, size - 1 < in.size() ? size - 1 : in.size());
  std::array<std::uint8_t, 64> out{};
  switch (data[0] % 12U) {
    case 0: {
      vio_can_state m{};
      vio_can_state_decode(in.data(), &m);
      vio_can_state_encode(&m, out.data());
      require_same_bits(out, in.data(), std::array<Span, 6>{{{0, 8}, {8, 40}, {48, 3}, {51, 1}, {52, 8}, {60, 1}}});
      break;
    }
    case 1: {
      vio_can_position_x m{};
      vio_can_position_x_decode(in.data(), &m);
      vio_can_position_x_encode(&m, out.data());
      require_same_bits(out, in.data(), std::array<Span, 4>{{{0, 8}, {8, 32}, {40, 16}, {56, 8}}});
      break;
    }
    case 2: {
      vio_can_position_y m{};
      vio_can_position_y_decode(in.data(), &m);
      vio_can_position_y_encode(&m, out.data());
      require_same_bits(out, in.data(), std::array<Span, 4>{{{0, 8}, {8, 32}, {40, 16}, {56, 8}}});
      break;
    }
    case 3: {
      vio_can_position_z m{};
      vio_can_position_z_decode(in.data(), &m);
      vio_can_position_z_encode(&m, out.data());
      require_same_bits(out, in.data(), std::array<Span, 3>{{{0, 8}, {8, 32}, {40, 16}}});
      break;
    }
    case 4: {
      vio_can_orientation m{};
      vio_can_orientation_decode(in.data(), &m);
      for (double q : {m.qx, m.qy, m.qz, m.qw}) require_unit_or_nan(q);
      vio_can_orientation_encode(&m, out.data());
      vio_can_orientation m2{};
      vio_can_orientation_decode(out.data(), &m2);
      if (m2.seq != m.seq || m2.qw < 0.0) std::abort();  // NaN compares false: fine
      break;
    }
    case 5: {
      vio_can_velocity m{};
      vio_can_velocity_decode(in.data(), &m);
      vio_can_velocity_encode(&m, out.data());
      require_same_bits(out, in.data(), std::array<Span, 4>{{{0, 8}, {8, 16}, {24, 16}, {40, 16}}});
      break;
    }
    case 6: {
      vio_can_angular_rate m{};
      vio_can_angular_rate_decode(in.data(), &m);
      vio_can_angular_rate_encode(&m, out.data());
      require_same_bits(out, in.data(), std::array<Span, 4>{{{0, 8}, {8, 16}, {24, 16}, {40, 16}}});
      break;
    }
    case 7: {
      vio_can_pose_fd m{};
      vio_can_pose_fd_decode(in.data(), &m);
      for (double q : m.q) require_unit_or_nan(q);
      vio_can_pose_fd_encode(&m, out.data());
      require_same_bits(out, in.data(),
                        std::array<Span, 20>{{{0, 8}, {8, 3}, {11, 1}, {12, 1}, {16, 8}, {24, 8}, {32, 8}, {64, 64},
                                              {128, 32}, {160, 32}, {192, 32}, {288, 16}, {304, 16}, {320, 16},
                                              {336, 16}, {352, 16}, {368, 16}, {384, 16}, {400, 16}, {416, 16}}});
      break;
    }
    case 8: {
      vio_can_wheel_speed m{};
      vio_can_wheel_speed_decode(in.data(), &m);
      vio_can_wheel_speed_encode(&m, out.data());
      require_same_bits(out, in.data(), std::array<Span, 3>{{{0, 16}, {16, 16}, {32, 8}}});
      break;
    }
    case 9: {
      vio_can_command_ack m{};
      vio_can_command_ack_decode(in.data(), &m);
      vio_can_command_ack_encode(&m, out.data());
      require_same_bits(out, in.data(), std::array<Span, 3>{{{0, 8}, {8, 8}, {16, 8}}});
      break;
    }
    case 10: {
      // An inbound frame as the bus would hand it over: id, flags and length from the payload.
      vio::hal::CanFrame f;
      f.id = 0x300U + (in[0] & 0x3FU);
      f.extended = (in[1] & 0x01U) != 0;
      f.fd = (in[1] & 0x02U) != 0;
      f.len = vio::hal::can_dlc_to_len(in[2], f.fd);
      for (std::size_t k = 0; k < f.len && k + 3 < in.size(); ++k) f.data[k] = in[k + 3];
      vio::firmware::InboundMessage msg;
      const auto r = vio::firmware::decode_inbound(f, 0x300U, msg);
      if (r == vio::firmware::InboundResult::ok) {
        const std::size_t min_len = msg.kind == vio::firmware::InboundKind::command ? VIO_CAN_COMMAND_MIN_LEN
                                                                                    : VIO_CAN_WHEEL_SPEED_MIN_LEN;
        if (f.fd || f.extended || f.len < min_len) std::abort();
      }
      if (r != vio::firmware::InboundResult::not_ours && f.extended) std::abort();
      break;
    }
    default: {
      // 40-bit time stamp unwrapping recovers any step of less than 2^39 us either way.
      std::uint64_t prev = 0;
      std::int64_t step = 0;
      std::memcpy(&prev, in.data(), sizeof prev);
      std::memcpy(&step, in.data() + 8, sizeof step);
      prev >>= 2;  // room for the step
      step %= (std::int64_t{1} << 39);
      if (step < 0 && static_cast<std::uint64_t>(-step) > prev) step = -step;
      const std::uint64_t truth = prev + static_cast<std::uint64_t>(step);
      const std::uint64_t raw40 = truth & ((std::uint64_t{1} << 40) - 1U);
      if (vio_can_unwrap_timestamp_us(prev, raw40) != truth) std::abort();
      break;
    }
  }
  return 0;
}
