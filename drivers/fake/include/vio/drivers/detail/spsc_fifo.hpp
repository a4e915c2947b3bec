#pragma once
// A bounded single-producer/single-consumer FIFO for the fakes' scripted queues (a test thread
// scripts, the code under test consumes). Storage is allocated once in the constructor.
//
// Why not rt::SpscRing: its capacity is a compile-time power of two with the slots inside the
// object, while the fakes' capacity is a constructor argument that tests choose per case — a few
// slots to provoke would_block / rx_overruns on a full queue, thousands to hold every CAN frame of a
// replay (FakeCanBus(clock, 16384)). One compile-time size would either make the full-queue tests
// impossible or put megabytes into every fake; a runtime size the fakes' interfaces already promise
// (any capacity > 0, not only powers of two) needs this small ring.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <vector>

namespace vio::drivers::detail {

// Lamport's ring: the producer owns tail_, the consumer owns head_; each reads the other's with
// acquire so the slot contents written before the publishing store are visible.
template <typename T>
class SpscFifo {
 public:
  explicit SpscFifo(std::size_t capacity) : slots_(capacity) {
    if (capacity == 0) {
      throw std::invalid_argument("SpscFifo: capacity must be > 0");
    }
  }

  [[nodiscard]] std::size_t capacity() const noexcept { return slots_.size(); }

  // Producer only. False when full.
  bool push(const T& v) noexcept {
    const std::uint64_t tail = tail_.load(std::memory_order_relaxed);
    if (tail - head_.load(std::memory_order_acquire) >= slots_.size()) {
      return false;
    }
    slots_[tail % slots_.size()] = v;
    tail_.store(tail + 1U, std::memory_order_release);
    return true;
  }

  // Consumer only. The oldest element, or nullptr when empty; valid until pop().
  [[nodiscard]] const T* front() const noexcept {
    const std::uint64_t head = head_.load(std::memory_order_relaxed);
    if (head == tail_.load(std::memory_order_acquire)) {
      return nullptr;
    }
    return &slots_[head % slots_.size()];
  }

  // Consumer only. Removes the oldest element; false when empty.
  bool pop() noexcept {
    const std::uint64_t head = head_.load(std::memory_order_relaxed);
    if (head == tail_.load(std::memory_order_acquire)) {
      return false;
    }
    head_.store(head + 1U, std::memory_order_release);
    return true;
  }

  // Consumer only. Moves the oldest element into out; false when empty.
  bool pop(T& out) noexcept {
    const T* f = front();
    if (f == nullptr) {
      return false;
    }
    out = *f;
    return pop();
  }

  // Any thread; a snapshot.
  [[nodiscard]] std::size_t size() const noexcept {
    return static_cast<std::size_t>(tail_.load(std::memory_order_acquire) -
                                    head_.load(std::memory_order_acquire));
  }

 private:
  std::vector<T> slots_;
  alignas(64) std::atomic<std::uint64_t> head_{0};
  alignas(64) std::atomic<std::uint64_t> tail_{0};
};

}  // namespace vio::drivers::detail
