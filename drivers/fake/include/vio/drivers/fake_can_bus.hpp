#pragma once
// FakeCanBus: a hal::CanBus for host tests. send() records frames into a preallocated ring the
// test drains with pop_sent(); receive() delivers scripted frames once the clock reaches their
// t_ns. The bus state and a full transmit queue are set by the test to exercise error paths.

#include <atomic>
#include <cstddef>
#include <cstdint>

#include "vio/drivers/detail/spsc_fifo.hpp"
#include "vio/hal/can_bus.hpp"
#include "vio/hal/clock.hpp"

namespace vio::drivers {

// Threads: send() from one thread and pop_sent() from one other; script_receive() from one
// thread and receive() from one other; the rest from any thread.
class FakeCanBus final : public hal::CanBus {
 public:
  // tx_capacity: frames send() can hold before would_block; rx_capacity: scripted frames.
  FakeCanBus(hal::Clock& clock, std::size_t tx_capacity = 64, std::size_t rx_capacity = 64);

  // Records f with t_ns = the clock's time of the call.
  [[nodiscard]] hal::IoStatus send(const hal::CanFrame& f) override;
  // Scripted frames are delivered in script order, each once the clock reaches its t_ns;
  // invalid ones are skipped and counted in bad_frames, as a driver discards malformed frames.
  [[nodiscard]] hal::IoStatus receive(hal::CanFrame& out, std::int64_t timeout_ns) override;
  [[nodiscard]] hal::CanErrorState error_state() const override;
  [[nodiscard]] hal::CanStats stats() const override;

  // Test side.
  // Queues a frame to arrive at f.t_ns; false (and rx_overruns += 1) when the script is full.
  bool script_receive(const hal::CanFrame& f) noexcept;
  // Takes the oldest frame sent; false when none is left.
  bool pop_sent(hal::CanFrame& out) noexcept;
  [[nodiscard]] std::size_t sent_pending() const noexcept;
  void set_error_state(hal::CanErrorState state) noexcept;
  // While true, send() returns would_block as with a full controller queue.
  void set_tx_queue_full(bool full) noexcept;

 private:
  hal::Clock& clock_;
  detail::SpscFifo<hal::CanFrame> tx_;
  detail::SpscFifo<hal::CanFrame> rx_;
  std::atomic<hal::CanErrorState> state_{hal::CanErrorState::active};
  std::atomic<bool> tx_full_forced_{false};

  std::atomic<std::uint64_t> tx_frames_{0};
  std::atomic<std::uint64_t> rx_frames_{0};
  std::atomic<std::uint64_t> tx_errors_{0};
  std::atomic<std::uint64_t> tx_queue_full_{0};
  std::atomic<std::uint64_t> rx_errors_{0};
  std::atomic<std::uint64_t> rx_overruns_{0};
  std::atomic<std::uint64_t> bad_frames_{0};
};

}  // namespace vio::drivers
