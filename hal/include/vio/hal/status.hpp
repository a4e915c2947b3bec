#pragma once
// Result of every hal/ I/O call. One small enum shared by all interfaces so upper layers handle
// failures the same way whatever the device (ArduPilot AP_HAL style: no exceptions on I/O paths).

#include <cstdint>

namespace vio::hal {

enum class IoStatus : std::uint8_t {
  ok,             // the call did what it says
  timeout,        // nothing arrived within the timeout (timeout_ns == 0 polls: nothing ready now)
  would_block,    // a never-blocking call could not proceed now (e.g. a full transmit queue)
  no_device,      // the device is absent, unplugged or its interface is down
  io_error,       // the transfer failed (bus error, controller error state, driver error)
  bad_data,       // malformed data: received from the device, or handed in by the caller
  not_started,    // the call needs start() first (or came after stop())
  end_of_stream,  // a finite source (replay, script) is exhausted; no more data will come
  unsupported,    // the device has no such feature (optional controls)
};

inline constexpr const char* to_string(IoStatus s) noexcept {
  switch (s) {
    case IoStatus::ok: return "ok";
    case IoStatus::timeout: return "timeout";
    case IoStatus::would_block: return "would_block";
    case IoStatus::no_device: return "no_device";
    case IoStatus::io_error: return "io_error";
    case IoStatus::bad_data: return "bad_data";
    case IoStatus::not_started: return "not_started";
    case IoStatus::end_of_stream: return "end_of_stream";
    case IoStatus::unsupported: return "unsupported";
  }
  return "unknown";  // only reachable through a cast of an out-of-range integer
}

}  // namespace vio::hal
