#include "vio/firmware/can_inbound_receiver.hpp"

#include <utility>

#include "vio/rt/clock.hpp"

namespace vio::firmware {

InboundCanReceiver::InboundCanReceiver(hal::CanBus& bus, CanCommandQueue& commands,
                                       const InboundCanReceiverConfig& config, WheelSpeedObserver* wheel)
    : bus_(bus), commands_(commands), config_(config), wheel_(wheel) {
  if (config_.receive_timeout_ns <= 0) config_.receive_timeout_ns = 20'000'000;
  if (config_.thread.name.empty()) config_.thread.name = "vio-can-rx";
}

InboundCanReceiver::~InboundCanReceiver() { stop(); }

std::string InboundCanReceiver::start() {
  if (thread_.joinable()) return "";
  exited_.store(false, std::memory_order_relaxed);
  thread_ = rt::RtThread(config_.thread, [this](rt::StopToken stop) { run(stop); });
  const rt::RtThreadReport& r = thread_.report();
  return r.all_ok() ? std::string() : r.to_string();
}

void InboundCanReceiver::stop() {
  if (!thread_.joinable()) return;
  thread_.request_stop();
  thread_.join();
}

void InboundCanReceiver::run(rt::StopToken stop) noexcept {
  if (config_.steady_state_hook != nullptr) config_.steady_state_hook(true);
  while (!stop.stop_requested()) poll_once(config_.receive_timeout_ns);
  if (config_.steady_state_hook != nullptr) config_.steady_state_hook(false);
  exited_.store(true, std::memory_order_release);
}

void InboundCanReceiver::poll_once(std::int64_t timeout_ns) noexcept {
  hal::CanFrame f;
  const hal::IoStatus st = bus_.receive(f, timeout_ns);
  loops_.fetch_add(1, std::memory_order_relaxed);
  if (st == hal::IoStatus::ok) {
    frames_.fetch_add(1, std::memory_order_relaxed);
    dispatch(f);
  } else if (st != hal::IoStatus::timeout) {
    // Bus-off or down: the bus returns at once, so wait out the timeout here instead of spinning.
    // The interface may come back (ip link set up, bus-off recovery); receive() is tried again then.
    bus_errors_.fetch_add(1, std::memory_order_relaxed);
    rt::sleep_for_ns(timeout_ns);
  }
}

void InboundCanReceiver::dispatch(const hal::CanFrame& f) noexcept {
  InboundMessage m;
  const InboundResult r = decode_inbound(f, config_.base_id, m);
  if (r == InboundResult::not_ours) {
    not_ours_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  if (m.kind == InboundKind::command) {
    commands_received_.fetch_add(1, std::memory_order_relaxed);
    if (r == InboundResult::malformed) commands_malformed_.fetch_add(1, std::memory_order_relaxed);
    if (!config_.commands) {
      commands_ignored_.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    const CanCommand c{f.t_ns, m.command.command, m.command.token, r == InboundResult::malformed};
    if (!commands_.push(c)) commands_dropped_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  // VIO_WheelSpeed.
  if (!config_.wheel_speed) {
    wheel_ignored_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  if (r == InboundResult::malformed) {
    wheel_malformed_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  wheel_received_.fetch_add(1, std::memory_order_relaxed);
  const std::uint8_t counter = m.wheel_speed.counter;
  if (have_wheel_counter_) {
    // Counter advances by 1 per frame, wrapping at 256: the frames in between were lost (a gap of
    // 0 means a repeat, which is not counted as lost).
    const auto gap = static_cast<std::uint8_t>(counter - last_wheel_counter_ - 1U);
    if (counter != last_wheel_counter_) wheel_lost_.fetch_add(gap, std::memory_order_relaxed);
  }
  have_wheel_counter_ = true;
  last_wheel_counter_ = counter;
  if (wheel_ != nullptr) wheel_->on_wheel_speed(WheelSpeedSample{f.t_ns, m.wheel_speed.speed_mps, m.wheel_speed.yaw_rate_rps});
}

InboundCanStats InboundCanReceiver::stats() const noexcept {
  InboundCanStats s;
  s.frames = frames_.load(std::memory_order_relaxed);
  s.not_ours = not_ours_.load(std::memory_order_relaxed);
  s.bus_errors = bus_errors_.load(std::memory_order_relaxed);
  s.commands_received = commands_received_.load(std::memory_order_relaxed);
  s.commands_malformed = commands_malformed_.load(std::memory_order_relaxed);
  s.commands_ignored = commands_ignored_.load(std::memory_order_relaxed);
  s.commands_dropped = commands_dropped_.load(std::memory_order_relaxed);
  s.wheel_speed_received = wheel_received_.load(std::memory_order_relaxed);
  s.wheel_speed_lost = wheel_lost_.load(std::memory_order_relaxed);
  s.wheel_speed_malformed = wheel_malformed_.load(std::memory_order_relaxed);
  s.wheel_speed_ignored = wheel_ignored_.load(std::memory_order_relaxed);
  return s;
}

ThreadProgress InboundCanReceiver::progress() const {
  ThreadProgress p;
  p.name = config_.thread.name;
  p.loops = loops_.load(std::memory_order_relaxed);
  p.exited = exited_.load(std::memory_order_acquire) || !thread_.joinable();
  return p;
}

}  // namespace vio::firmware
