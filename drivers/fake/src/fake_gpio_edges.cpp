#include "vio/drivers/fake_gpio_edges.hpp"

#include "scripted_wait.hpp"
#include "take_one.hpp"

namespace vio::drivers {

FakeGpioEdges::FakeGpioEdges(hal::Clock& clock, std::size_t capacity)
    : clock_(clock), script_(capacity) {}

bool FakeGpioEdges::script_edge(std::int64_t t_ns, std::uint32_t line, bool rising) noexcept {
  hal::GpioEdge e;
  e.t_ns = t_ns;
  e.seq = next_seq_++;
  e.line = line;
  e.rising = rising;
  return script_.push(e);
}

hal::IoStatus FakeGpioEdges::wait(hal::GpioEdge& out, std::int64_t timeout_ns) {
  if (!connected_.load(std::memory_order_acquire)) {
    read_errors_.fetch_add(1U, std::memory_order_relaxed);
    return hal::IoStatus::no_device;
  }
  if (detail::take_one(wait_failures_pending_)) {
    read_errors_.fetch_add(1U, std::memory_order_relaxed);
    return hal::IoStatus::io_error;
  }
  return detail::wait_for_script(clock_, timeout_ns, [&](std::int64_t now) {
    for (const hal::GpioEdge* next = script_.front(); next != nullptr && next->t_ns <= now && detail::take_one(drops_pending_);
         next = script_.front()) {
      dropped_.fetch_add(1U, std::memory_order_relaxed);
      script_.pop();
    }
    return detail::take_due_front(script_, now, out, edges_);
  });
}

hal::GpioEdgesStats FakeGpioEdges::stats() const {
  hal::GpioEdgesStats s;
  s.edges = edges_.load(std::memory_order_relaxed);
  s.dropped = dropped_.load(std::memory_order_relaxed);
  s.read_errors = read_errors_.load(std::memory_order_relaxed);
  return s;
}

void FakeGpioEdges::drop_next(std::uint64_t n) noexcept {
  drops_pending_.fetch_add(n, std::memory_order_acq_rel);
}

void FakeGpioEdges::fail_next_waits(std::uint32_t n) noexcept {
  wait_failures_pending_.fetch_add(n, std::memory_order_acq_rel);
}

void FakeGpioEdges::set_connected(bool connected) noexcept {
  connected_.store(connected, std::memory_order_release);
}

}  // namespace vio::drivers
