#include "vio/drivers/fake_gpio_output.hpp"

#include "take_one.hpp"

namespace vio::drivers {

FakeGpioOutput::FakeGpioOutput(hal::Clock& clock, std::size_t capacity, FakeGpioLoopback loopback,
                               bool initial_level)
    : clock_(clock), writes_(capacity), loopback_(loopback), level_(initial_level) {}

hal::IoStatus FakeGpioOutput::set(bool level, std::int64_t* t_ns_out) {
  if (!connected_.load(std::memory_order_acquire)) {
    return hal::IoStatus::no_device;
  }
  if (detail::take_one(set_failures_pending_)) {
    return hal::IoStatus::io_error;
  }
  const std::int64_t t_ns = clock_.now_ns();
  const bool was = level_.exchange(level, std::memory_order_acq_rel);
  if (!writes_.push(FakeGpioWrite{t_ns, level})) {
    writes_unrecorded_.fetch_add(1U, std::memory_order_relaxed);
  }
  if (loopback_.edges != nullptr && was != level) {
    loopback_.edges->script_edge(t_ns + loopback_.delay_ns, loopback_.line, level);
  }
  if (t_ns_out != nullptr) {
    *t_ns_out = t_ns;
  }
  return hal::IoStatus::ok;
}

bool FakeGpioOutput::pop_write(FakeGpioWrite& out) noexcept { return writes_.pop(out); }

bool FakeGpioOutput::level() const noexcept { return level_.load(std::memory_order_acquire); }

std::uint64_t FakeGpioOutput::writes_unrecorded() const noexcept {
  return writes_unrecorded_.load(std::memory_order_relaxed);
}

void FakeGpioOutput::fail_next_sets(std::uint32_t n) noexcept {
  set_failures_pending_.fetch_add(n, std::memory_order_acq_rel);
}

void FakeGpioOutput::set_connected(bool connected) noexcept {
  connected_.store(connected, std::memory_order_release);
}

}  // namespace vio::drivers
