#pragma once
// The timed wait shared by the fakes' scripted sources (FakeImu, FakeCanBus, FakeGpioEdges): hand
// out what is due at the clock's time, else sleep (through hal::Clock, so instantly with a FakeClock)
// until the next scripted item's time or the deadline, whichever comes first, and try again.

#include <atomic>
#include <cstdint>

#include "vio/drivers/detail/deadline.hpp"
#include "vio/hal/clock.hpp"
#include "vio/hal/status.hpp"

namespace vio::drivers::detail {

// What one delivery attempt found.
struct ScriptStep {
  enum class Kind : std::uint8_t { done, wait_until, empty };
  Kind kind = Kind::empty;
  hal::IoStatus status = hal::IoStatus::timeout;  // for done
  std::int64_t next_t_ns = 0;                     // for wait_until

  // The call ends with `s` (delivered, an error, the end of the script).
  static ScriptStep done(hal::IoStatus s) noexcept { return {Kind::done, s, 0}; }
  // The next scripted item falls due at t_ns.
  static ScriptStep wait_until(std::int64_t t_ns) noexcept { return {Kind::wait_until, hal::IoStatus::timeout, t_ns}; }
  // Nothing is scripted (yet): wait out the timeout.
  static ScriptStep empty() noexcept { return {}; }
};

// Calls try_deliver(now_ns) -> ScriptStep until it is done or the next item falls after the deadline
// (now + timeout_ns; a negative timeout polls). Allocates nothing.
template <typename TryDeliver>
hal::IoStatus wait_for_script(hal::Clock& clock, std::int64_t timeout_ns, TryDeliver&& try_deliver) {
  std::int64_t now = clock.now_ns();
  const std::int64_t deadline = deadline_ns(now, timeout_ns);
  for (;;) {
    const ScriptStep step = try_deliver(now);
    if (step.kind == ScriptStep::Kind::done) {
      return step.status;
    }
    if (step.kind == ScriptStep::Kind::empty || step.next_t_ns > deadline) {
      clock.sleep_until_ns(deadline);
      return hal::IoStatus::timeout;
    }
    clock.sleep_until_ns(step.next_t_ns);
    now = clock.now_ns();
  }
}

// The common end of a delivery attempt over a scripted FIFO (detail::SpscFifo of items with t_ns):
// its oldest item is handed out once due, and counted in `delivered`.
template <typename Fifo, typename T>
ScriptStep take_due_front(Fifo& fifo, std::int64_t now_ns, T& out, std::atomic<std::uint64_t>& delivered) noexcept {
  const T* next = fifo.front();
  if (next == nullptr) {
    return ScriptStep::empty();
  }
  if (next->t_ns > now_ns) {
    return ScriptStep::wait_until(next->t_ns);
  }
  out = *next;
  fifo.pop();
  delivered.fetch_add(1U, std::memory_order_relaxed);
  return ScriptStep::done(hal::IoStatus::ok);
}

}  // namespace vio::drivers::detail
