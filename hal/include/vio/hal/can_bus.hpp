#pragma once
// CAN bus interface (classic CAN 2.0 and CAN FD), shaped after SocketCAN: a non-blocking send into
// the controller's transmit queue and a receive with timeout.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>

#include "vio/hal/status.hpp"

namespace vio::hal {

struct CanFrame {
  std::uint32_t id = 0;   // 11-bit (standard) or 29-bit (extended) identifier, no flag bits
  bool extended = false;  // 29-bit identifier
  bool fd = false;        // CAN FD frame (up to 64 data bytes)
  bool brs = false;       // FD bit-rate switch for the data phase; only with fd
  std::uint8_t len = 0;   // data bytes: classic 0..8; FD one of 0..8,12,16,20,24,32,48,64
  std::array<std::uint8_t, 64> data{};
  std::int64_t t_ns = 0;  // receive: reception time; send: ignored by the bus (the fake records
                          // its own clock)
};

inline constexpr std::uint32_t can_std_id_max = 0x7FFU;       // 11 bits
inline constexpr std::uint32_t can_ext_id_max = 0x1FFFFFFFU;  // 29 bits
inline constexpr std::uint8_t can_classic_len_max = 8;
inline constexpr std::uint8_t can_fd_len_max = 64;

// Data length code to byte count, ISO 11898-1:2015 DLC coding (the same table as Linux
// can_fd_dlc2len()): DLC 0..8 are 0..8 bytes; 9..15 are 12,16,20,24,32,48,64 bytes in FD and
// 8 bytes in classic CAN. Only the low 4 bits of dlc count.
inline constexpr std::uint8_t can_dlc_to_len(std::uint8_t dlc, bool fd) noexcept {
  constexpr std::array<std::uint8_t, 16> fd_len{0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};
  const auto code = static_cast<std::uint8_t>(dlc & 0x0FU);
  if (!fd) {
    return code > 8 ? std::uint8_t{8} : code;
  }
  return fd_len[code];
}

// Byte count to DLC; nullopt when len is not a length a frame of that kind can carry.
inline constexpr std::optional<std::uint8_t> can_len_to_dlc(std::size_t len, bool fd) noexcept {
  if (len <= 8) {
    return static_cast<std::uint8_t>(len);
  }
  if (!fd) {
    return std::nullopt;
  }
  for (std::uint8_t dlc = 9; dlc < 16; ++dlc) {
    if (can_dlc_to_len(dlc, true) == len) {
      return dlc;
    }
  }
  return std::nullopt;
}

inline constexpr bool is_valid_can_len(std::size_t len, bool fd) noexcept {
  return can_len_to_dlc(len, fd).has_value();
}

// Smallest valid FD length >= n (an FD payload is padded up to it); nullopt for n > 64.
inline constexpr std::optional<std::uint8_t> can_fd_padded_len(std::size_t n) noexcept {
  for (std::uint8_t dlc = 0; dlc < 16; ++dlc) {
    if (can_dlc_to_len(dlc, true) >= n) {
      return can_dlc_to_len(dlc, true);
    }
  }
  return std::nullopt;
}

// A frame a controller can put on the wire: identifier within its width, a valid length for
// its kind, and BRS only on FD frames.
inline constexpr bool is_valid_can_frame(const CanFrame& f) noexcept {
  const std::uint32_t id_max = f.extended ? can_ext_id_max : can_std_id_max;
  return f.id <= id_max && is_valid_can_len(f.len, f.fd) && (f.fd || !f.brs);
}

// Fault confinement states of ISO 11898-1 (error counters TEC/REC), plus `down` for an
// interface that is administratively down or gone.
enum class CanErrorState : std::uint8_t {
  active,   // TEC and REC < 96: normal
  warning,  // a counter >= 96: still sending and receiving
  passive,  // a counter >= 128: sending and receiving, passive error flags only
  bus_off,  // TEC >= 256: the controller has left the bus
  down,     // the interface is down or absent
};

inline constexpr const char* to_string(CanErrorState s) noexcept {
  switch (s) {
    case CanErrorState::active: return "active";
    case CanErrorState::warning: return "warning";
    case CanErrorState::passive: return "passive";
    case CanErrorState::bus_off: return "bus_off";
    case CanErrorState::down: return "down";
  }
  return "unknown";
}

struct CanStats {
  std::uint64_t tx_frames = 0;      // frames accepted by send()
  std::uint64_t rx_frames = 0;      // frames returned by receive()
  std::uint64_t tx_errors = 0;      // sends refused for the bus state (bus_off / down) or failed
  std::uint64_t tx_queue_full = 0;  // sends refused with would_block
  std::uint64_t rx_errors = 0;      // receives that failed (bus_off / down / controller error)
  std::uint64_t rx_overruns = 0;    // received frames lost to a full receive queue
  std::uint64_t bad_frames = 0;     // invalid frames handed to send() or received malformed
};

// Threads: send() from one thread, receive() from one (other) thread, the rest from any.
class CanBus {
 public:
  virtual ~CanBus() = default;

  // Queues f for transmission; never blocks. ok; would_block when the transmit queue is full;
  // bad_data for a frame that fails is_valid_can_frame(); io_error in bus_off; no_device when down.
  [[nodiscard]] virtual IoStatus send(const CanFrame& f) = 0;
  // Waits at most timeout_ns (0 = poll) for the next frame. ok; timeout; io_error in bus_off;
  // no_device when down. Allocates nothing.
  [[nodiscard]] virtual IoStatus receive(CanFrame& out, std::int64_t timeout_ns) = 0;

  [[nodiscard]] virtual CanErrorState error_state() const = 0;
  [[nodiscard]] virtual CanStats stats() const = 0;
};

}  // namespace vio::hal
