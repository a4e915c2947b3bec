#pragma once
// FakeGpioOutput: a hal::GpioOutput for host tests. Every set() is recorded with its time; an
// optional loopback turns level changes into edges on a FakeGpioEdges line, as if the output
// were wired to an input (a camera trigger looped back to a strobe input).

#include <atomic>
#include <cstddef>
#include <cstdint>

#include "vio/drivers/detail/spsc_fifo.hpp"
#include "vio/drivers/fake_gpio_edges.hpp"
#include "vio/hal/clock.hpp"
#include "vio/hal/gpio_edges.hpp"

namespace vio::drivers {

struct FakeGpioWrite {
  std::int64_t t_ns = 0;
  bool level = false;
};

struct FakeGpioLoopback {
  FakeGpioEdges* edges = nullptr;  // null: no loopback
  std::uint32_t line = 0;
  std::int64_t delay_ns = 0;  // wire + input latency added to the edge's t_ns
};

// Threads: set() from one thread, pop_write() from one other; the rest from any thread.
class FakeGpioOutput final : public hal::GpioOutput {
 public:
  // capacity: writes kept for pop_write(); when full, further writes still happen but are not
  // recorded (counted by writes_unrecorded()).
  FakeGpioOutput(hal::Clock& clock, std::size_t capacity = 256, FakeGpioLoopback loopback = {},
                 bool initial_level = false);

  [[nodiscard]] hal::IoStatus set(bool level, std::int64_t* t_ns_out) override;

  bool pop_write(FakeGpioWrite& out) noexcept;
  [[nodiscard]] bool level() const noexcept;
  [[nodiscard]] std::uint64_t writes_unrecorded() const noexcept;

  void fail_next_sets(std::uint32_t n) noexcept;  // io_error, the line keeps its level
  void set_connected(bool connected) noexcept;    // false: set() returns no_device

 private:
  hal::Clock& clock_;
  detail::SpscFifo<FakeGpioWrite> writes_;
  FakeGpioLoopback loopback_;
  std::atomic<bool> level_;
  std::atomic<bool> connected_{true};
  std::atomic<std::uint32_t> set_failures_pending_{0};
  std::atomic<std::uint64_t> writes_unrecorded_{0};
};

}  // namespace vio::drivers
