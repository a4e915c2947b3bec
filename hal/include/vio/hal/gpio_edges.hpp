#pragma once
// GPIO interfaces: timestamped input edges (camera strobe, PPS, IMU data-ready) read as kernel
// line events (libgpiod v2 edge events), and an output line used to trigger a camera.

#include <cstdint>

#include "vio/hal/status.hpp"

namespace vio::hal {

struct GpioEdge {
  std::int64_t t_ns = 0;   // edge instant, monotonic time base (kernel event timestamp)
  std::uint64_t seq = 0;   // event counter; a gap means events lost to an overflowing kernel queue
  std::uint32_t line = 0;  // line offset on its chip
  bool rising = false;     // true: low-to-high
};

struct GpioEdgesStats {
  std::uint64_t edges = 0;        // edges returned by wait()
  std::uint64_t dropped = 0;      // edges lost, from gaps in seq
  std::uint64_t read_errors = 0;  // waits that failed (io_error / no_device)
};

// Threads: wait() from one thread; stats() from any.
class GpioEdges {
 public:
  virtual ~GpioEdges() = default;
  // Waits at most timeout_ns (0 = poll) for the next edge, oldest first. ok, timeout,
  // no_device or io_error. Allocates nothing.
  [[nodiscard]] virtual IoStatus wait(GpioEdge& out, std::int64_t timeout_ns) = 0;
  [[nodiscard]] virtual GpioEdgesStats stats() const = 0;
};

// Threads: set() from one thread.
class GpioOutput {
 public:
  virtual ~GpioOutput() = default;
  // Drives the line to level and, when t_ns_out is not null, stores the monotonic time taken
  // right after the write went out (the trigger instant to pair with the exposure). Never blocks.
  [[nodiscard]] virtual IoStatus set(bool level, std::int64_t* t_ns_out) = 0;
};

}  // namespace vio::hal
