#include "vio/firmware/candump_log_bus.hpp"

#include <chrono>

#include "vio/rt/spsc_ring.hpp"

namespace vio::firmware {

struct CandumpLogBus::Queue {
  struct Item {
    hal::CanFrame frame;
    std::int64_t t_ns = 0;
  };
  rt::SpscRing<Item, ring_capacity> ring;
};

CandumpLogBus::CandumpLogBus(const std::string& path, hal::Clock& clock, std::string_view iface)
    : clock_(clock), writer_(path, iface), queue_(std::make_unique<Queue>()) {
  thread_ = std::thread([this] { writer_main(); });
}

CandumpLogBus::~CandumpLogBus() {
  stop_.store(true, std::memory_order_release);
  if (thread_.joinable()) thread_.join();
}

hal::IoStatus CandumpLogBus::send(const hal::CanFrame& f) {
  if (!hal::is_valid_can_frame(f)) {
    bad_frames_.fetch_add(1, std::memory_order_relaxed);
    return hal::IoStatus::bad_data;
  }
  if (down_.load(std::memory_order_acquire)) {
    tx_errors_.fetch_add(1, std::memory_order_relaxed);
    return hal::IoStatus::no_device;
  }
  if (!queue_->ring.try_push(Queue::Item{f, clock_.now_ns()})) {
    queue_full_.fetch_add(1, std::memory_order_relaxed);
    return hal::IoStatus::would_block;
  }
  accepted_.fetch_add(1, std::memory_order_release);
  return hal::IoStatus::ok;
}

hal::IoStatus CandumpLogBus::receive(hal::CanFrame& /*out*/, std::int64_t timeout_ns) {
  if (timeout_ns > 0) clock_.sleep_until_ns(clock_.now_ns() + timeout_ns);
  return down_.load(std::memory_order_acquire) ? hal::IoStatus::no_device : hal::IoStatus::timeout;
}

hal::CanErrorState CandumpLogBus::error_state() const {
  return down_.load(std::memory_order_acquire) ? hal::CanErrorState::down : hal::CanErrorState::active;
}

hal::CanStats CandumpLogBus::stats() const {
  hal::CanStats s;
  s.tx_frames = accepted_.load(std::memory_order_relaxed);
  s.tx_queue_full = queue_full_.load(std::memory_order_relaxed);
  s.bad_frames = bad_frames_.load(std::memory_order_relaxed);
  s.tx_errors = tx_errors_.load(std::memory_order_relaxed);
  return s;
}

bool CandumpLogBus::flush() {
  const std::uint64_t target = accepted_.load(std::memory_order_acquire);
  flush_target_.store(target, std::memory_order_release);
  while (flushed_.load(std::memory_order_acquire) < target) {
    if (down_.load(std::memory_order_acquire)) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return !down_.load(std::memory_order_acquire);
}

void CandumpLogBus::writer_main() {
  for (;;) {
    const bool stopping = stop_.load(std::memory_order_acquire);
    bool wrote = false;
    Queue::Item item;
    while (queue_->ring.try_pop(item)) {
      wrote = true;
      if (!down_.load(std::memory_order_relaxed) && !writer_.write(item.frame, item.t_ns)) {
        tx_errors_.fetch_add(1, std::memory_order_relaxed);
        down_.store(true, std::memory_order_release);
      }
      written_.fetch_add(1, std::memory_order_release);
    }
    // flush() asks for everything up to its target; frames pushed after it read the target may
    // or may not be included.
    const std::uint64_t done = written_.load(std::memory_order_relaxed);
    const std::uint64_t target = flush_target_.load(std::memory_order_acquire);
    if (stopping || (target > flushed_.load(std::memory_order_relaxed) && done >= target)) {
      if (!writer_.flush()) down_.store(true, std::memory_order_release);
      flushed_.store(done, std::memory_order_release);
    }
    if (stopping) return;
    if (!wrote) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

}  // namespace vio::firmware
