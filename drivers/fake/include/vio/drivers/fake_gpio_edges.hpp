#pragma once
// FakeGpioEdges: a hal::GpioEdges for host tests. Scripted edges are numbered in script order
// (the kernel's line sequence number) and delivered once the clock reaches their t_ns.

#include <atomic>
#include <cstddef>
#include <cstdint>

#include "vio/drivers/detail/spsc_fifo.hpp"
#include "vio/hal/clock.hpp"
#include "vio/hal/gpio_edges.hpp"

namespace vio::drivers {

// Threads: script_edge() from one thread (or a FakeGpioOutput loopback), wait() from one other;
// fault injection and stats() from any thread.
class FakeGpioEdges final : public hal::GpioEdges {
 public:
  FakeGpioEdges(hal::Clock& clock, std::size_t capacity = 256);

  [[nodiscard]] hal::IoStatus wait(hal::GpioEdge& out, std::int64_t timeout_ns) override;
  [[nodiscard]] hal::GpioEdgesStats stats() const override;

  // Queues an edge at t_ns (script edges in time order); its seq is the number of edges scripted
  // before it. False when the script is full (the edge is lost, and so is its seq number).
  bool script_edge(std::int64_t t_ns, std::uint32_t line, bool rising) noexcept;

  // Fault injection; applies from the next wait().
  // Loses the next n edges due (a kernel event-queue overflow): a seq gap, dropped += n.
  void drop_next(std::uint64_t n) noexcept;
  void fail_next_waits(std::uint32_t n) noexcept;  // io_error, read_errors += n
  void set_connected(bool connected) noexcept;     // false: wait() returns no_device

 private:
  hal::Clock& clock_;
  detail::SpscFifo<hal::GpioEdge> script_;
  std::uint64_t next_seq_ = 0;  // script side

  std::atomic<bool> connected_{true};
  std::atomic<std::uint64_t> drops_pending_{0};
  std::atomic<std::uint32_t> wait_failures_pending_{0};

  std::atomic<std::uint64_t> edges_{0};
  std::atomic<std::uint64_t> dropped_{0};
  std::atomic<std::uint64_t> read_errors_{0};
};

}  // namespace vio::drivers
