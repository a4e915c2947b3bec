#pragma once
// SpscRing<T, N>: a bounded, lock-free, wait-free single-producer / single-consumer ring buffer.
//
// Exactly one thread may call the producer operations (try_push, try_emplace) and exactly one
// (possibly different) thread the consumer operations (try_pop, front, pop). size_approx(),
// capacity() and empty() may be called from either side. Nothing allocates: the N slots live inside
// the object (put a large ring on the heap once, at start-up, e.g. with std::make_unique).
//
// Indices. `tail_` (next slot to write, owned by the producer) and `head_` (next slot to read, owned
// by the consumer) are free-running 64-bit counters; the slot of a position is `pos & (N - 1)`. The
// ring is empty when head == tail and full when tail - head == N, so all N slots are usable and no
// slot is sacrificed to tell full from empty. A 64-bit counter does not wrap in practice (at 10^9
// items/s it takes 584 years); unsigned wrap-around would still be harmless as only differences
// are used.
//
// Memory ordering (the only two synchronising pairs):
//   1. producer: construct T in slot(t); tail_.store(t + 1, release)
//      consumer: tail_.load(acquire) sees t + 1  =>  the construction of slot(t) happens-before the
//      consumer reads it.
//   2. consumer: read / destroy T in slot(h); head_.store(h + 1, release)
//      producer: head_.load(acquire) sees h + 1  =>  the consumer is done with slot(h) before the
//      producer constructs a new element there.
// Each side loads its *own* index with relaxed order (only it writes it). To avoid pulling the other
// side's cache line on every operation, each side keeps a private cached copy of the opposite index
// (`head_cache_` for the producer, `tail_cache_` for the consumer) and reloads the shared one only
// when the cached value says "full" (producer) or "empty" (consumer). A stale cache is always
// conservative: the real head/tail can only have moved in the direction that frees space / adds
// items. head_ and tail_ (each with its owner's cache) sit on separate cache lines, and the slots
// start on a third, so the two threads write disjoint lines except for the slot being handed over.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <new>
#include <type_traits>
#include <utility>

#include "vio/rt/cache_line.hpp"

namespace vio::rt {

template <class T, std::size_t N>
class SpscRing {
  static_assert(N >= 1 && (N & (N - 1)) == 0, "SpscRing: N must be a power of two");
  static_assert(std::is_nothrow_destructible_v<T>, "SpscRing: T must be nothrow destructible");
  static_assert(std::atomic<std::uint64_t>::is_always_lock_free, "SpscRing needs lock-free 64-bit atomics");

 public:
  using value_type = T;

  SpscRing() noexcept = default;
  SpscRing(const SpscRing&) = delete;
  SpscRing& operator=(const SpscRing&) = delete;
  SpscRing(SpscRing&&) = delete;
  SpscRing& operator=(SpscRing&&) = delete;

  // Destroys the elements still queued. No thread may be using the ring any more.
  ~SpscRing() {
    std::uint64_t h = head_.load(std::memory_order_relaxed);
    const std::uint64_t t = tail_.load(std::memory_order_relaxed);
    for (; h != t; ++h) std::destroy_at(slot(h));
  }

  static constexpr std::size_t capacity() noexcept { return N; }

  // ---- producer side ---------------------------------------------------------------------------

  // Constructs T(args...) in the next free slot. Returns false (constructing nothing) when full.
  // If the constructor throws, nothing is published and the ring is unchanged.
  template <class... A>
  bool try_emplace(A&&... args) noexcept(std::is_nothrow_constructible_v<T, A&&...>)
    requires std::is_constructible_v<T, A&&...>
  {
    const std::uint64_t t = tail_.load(std::memory_order_relaxed);  // own index
    if (t - head_cache_ == N) {
      head_cache_ = head_.load(std::memory_order_acquire);  // pairs with pop()'s release (pair 2)
      if (t - head_cache_ == N) return false;
    }
    ::new (static_cast<void*>(slot(t))) T(std::forward<A>(args)...);
    tail_.store(t + 1, std::memory_order_release);  // publishes the element (pair 1)
    return true;
  }

  bool try_push(const T& v) noexcept
    requires std::is_nothrow_copy_constructible_v<T>
  {
    return try_emplace(v);
  }

  bool try_push(T&& v) noexcept
    requires std::is_nothrow_move_constructible_v<T>
  {
    return try_emplace(std::move(v));
  }

  // ---- consumer side ---------------------------------------------------------------------------

  // The oldest element, or nullptr when empty. Valid until pop().
  T* front() noexcept {
    const std::uint64_t h = head_.load(std::memory_order_relaxed);  // own index
    if (h == tail_cache_) {
      tail_cache_ = tail_.load(std::memory_order_acquire);  // pairs with try_emplace's release (pair 1)
      if (h == tail_cache_) return nullptr;
    }
    return slot(h);
  }

  // Destroys the oldest element. Precondition: front() != nullptr (checked only by the caller).
  void pop() noexcept {
    const std::uint64_t h = head_.load(std::memory_order_relaxed);
    std::destroy_at(slot(h));
    head_.store(h + 1, std::memory_order_release);  // hands the slot back (pair 2)
  }

  // Moves the oldest element into `out` and removes it. Returns false when empty.
  bool try_pop(T& out) noexcept
    requires std::is_nothrow_move_assignable_v<T>
  {
    T* p = front();
    if (p == nullptr) return false;
    out = std::move(*p);
    pop();
    return true;
  }

  // ---- either side -----------------------------------------------------------------------------

  // A snapshot that may be stale by the time it is returned; exact when neither side is active.
  // head is loaded before tail, so the difference is never negative; it is clamped to N because the
  // producer may have refilled slots freed between the two loads.
  std::size_t size_approx() const noexcept {
    const std::uint64_t h = head_.load(std::memory_order_acquire);
    const std::uint64_t t = tail_.load(std::memory_order_acquire);
    const std::uint64_t n = t - h;
    return n > N ? N : static_cast<std::size_t>(n);
  }

  bool empty() const noexcept { return size_approx() == 0; }

 private:
  T* slot(std::uint64_t pos) noexcept {
    return std::launder(reinterpret_cast<T*>(&storage_[static_cast<std::size_t>(pos & (N - 1))]));
  }

  struct alignas(T) Slot {
    unsigned char bytes[sizeof(T)];
  };

  // Producer's line: its index and its cached copy of the consumer's index.
  alignas(kCacheLineSize) std::atomic<std::uint64_t> tail_{0};
  std::uint64_t head_cache_ = 0;
  // Consumer's line.
  alignas(kCacheLineSize) std::atomic<std::uint64_t> head_{0};
  std::uint64_t tail_cache_ = 0;
  // Slots start on their own line; the trailing member keeps whatever follows the ring off the last one.
  alignas(kCacheLineSize) Slot storage_[N];
  [[maybe_unused]] alignas(kCacheLineSize) unsigned char tail_padding_[1] = {};
};

}  // namespace vio::rt
