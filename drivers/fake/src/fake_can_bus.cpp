#include "vio/drivers/fake_can_bus.hpp"

#include "scripted_wait.hpp"

namespace vio::drivers {

FakeCanBus::FakeCanBus(hal::Clock& clock, std::size_t tx_capacity, std::size_t rx_capacity)
    : clock_(clock), tx_(tx_capacity), rx_(rx_capacity) {}

hal::IoStatus FakeCanBus::send(const hal::CanFrame& f) {
  if (!hal::is_valid_can_frame(f)) {
    bad_frames_.fetch_add(1U, std::memory_order_relaxed);
    return hal::IoStatus::bad_data;
  }
  switch (state_.load(std::memory_order_acquire)) {
    case hal::CanErrorState::down:
      tx_errors_.fetch_add(1U, std::memory_order_relaxed);
      return hal::IoStatus::no_device;
    case hal::CanErrorState::bus_off:
      tx_errors_.fetch_add(1U, std::memory_order_relaxed);
      return hal::IoStatus::io_error;
    case hal::CanErrorState::active:
    case hal::CanErrorState::warning:
    case hal::CanErrorState::passive:
      break;
  }
  hal::CanFrame recorded = f;
  recorded.t_ns = clock_.now_ns();
  if (tx_full_forced_.load(std::memory_order_acquire) || !tx_.push(recorded)) {
    tx_queue_full_.fetch_add(1U, std::memory_order_relaxed);
    return hal::IoStatus::would_block;
  }
  tx_frames_.fetch_add(1U, std::memory_order_relaxed);
  return hal::IoStatus::ok;
}

hal::IoStatus FakeCanBus::receive(hal::CanFrame& out, std::int64_t timeout_ns) {
  return detail::wait_for_script(clock_, timeout_ns, [&](std::int64_t now) {
    switch (state_.load(std::memory_order_acquire)) {
      case hal::CanErrorState::down:
        rx_errors_.fetch_add(1U, std::memory_order_relaxed);
        return detail::ScriptStep::done(hal::IoStatus::no_device);
      case hal::CanErrorState::bus_off:
        rx_errors_.fetch_add(1U, std::memory_order_relaxed);
        return detail::ScriptStep::done(hal::IoStatus::io_error);
      case hal::CanErrorState::active:
      case hal::CanErrorState::warning:
      case hal::CanErrorState::passive:
        break;
    }
    for (const hal::CanFrame* next = rx_.front(); next != nullptr && !hal::is_valid_can_frame(*next); next = rx_.front()) {
      bad_frames_.fetch_add(1U, std::memory_order_relaxed);
      rx_.pop();
    }
    return detail::take_due_front(rx_, now, out, rx_frames_);
  });
}

hal::CanErrorState FakeCanBus::error_state() const {
  return state_.load(std::memory_order_acquire);
}

hal::CanStats FakeCanBus::stats() const {
  hal::CanStats s;
  s.tx_frames = tx_frames_.load(std::memory_order_relaxed);
  s.rx_frames = rx_frames_.load(std::memory_order_relaxed);
  s.tx_errors = tx_errors_.load(std::memory_order_relaxed);
  s.tx_queue_full = tx_queue_full_.load(std::memory_order_relaxed);
  s.rx_errors = rx_errors_.load(std::memory_order_relaxed);
  s.rx_overruns = rx_overruns_.load(std::memory_order_relaxed);
  s.bad_frames = bad_frames_.load(std::memory_order_relaxed);
  return s;
}

bool FakeCanBus::script_receive(const hal::CanFrame& f) noexcept {
  if (!rx_.push(f)) {
    rx_overruns_.fetch_add(1U, std::memory_order_relaxed);
    return false;
  }
  return true;
}

bool FakeCanBus::pop_sent(hal::CanFrame& out) noexcept { return tx_.pop(out); }

std::size_t FakeCanBus::sent_pending() const noexcept { return tx_.size(); }

void FakeCanBus::set_error_state(hal::CanErrorState state) noexcept {
  state_.store(state, std::memory_order_release);
}

void FakeCanBus::set_tx_queue_full(bool full) noexcept {
  tx_full_forced_.store(full, std::memory_order_release);
}

}  // namespace vio::drivers
