#pragma once
// rt::BufferPool: a fixed set of equally sized, aligned byte buffers allocated once, handed out by
// index. Built for zero-copy pipelines (a producer fills a buffer, passes the index through a
// queue, the consumer releases it) where nothing may allocate or lock after start.
//
// Free list: a lock-free index stack (Treiber, "Systems Programming: Coping with Parallelism",
// IBM RJ 5118, 1986) over a fixed array of next-links. The head word packs the top index with a
// 32-bit tag that changes on every successful CAS, so a pop that read a stale next-link fails its
// CAS instead of corrupting the list (the ABA problem). Each buffer also carries an in-use flag so
// a double or bogus release is refused instead of putting an index on the list twice.
//
// Threads: try_acquire(), release(), buffer() and available() may be called from any number of
// threads at once (in particular one acquiring and one releasing thread). The constructor and
// destructor must not overlap with any other call. All of them except the constructor are
// lock-free and allocate nothing. A buffer's contents belong to whoever holds its index;
// release() publishes the holder's writes to the next acquirer (release/acquire ordering).

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <new>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>

namespace vio::rt {

namespace buffer_pool_detail {
// Free-list link and in-use flag of one buffer.
struct Slot {
  std::atomic<std::uint32_t> next{std::numeric_limits<std::uint32_t>::max()};
  std::atomic<bool> in_use{false};
};
// Frees storage obtained from the aligned operator new[].
struct AlignedDelete {
  std::size_t alignment = 1;
  void operator()(std::uint8_t* p) const noexcept {
    ::operator delete[](p, std::align_val_t{alignment});
  }
};
}  // namespace buffer_pool_detail

class BufferPool {
 public:
  // count buffers of size_bytes each, every buffer aligned to alignment (a power of two).
  // Throws std::invalid_argument on a zero count/size, a bad alignment or a size overflow, and
  // std::bad_alloc when memory is short. Buffers are zero-filled, which also pre-faults them.
  BufferPool(std::uint32_t count, std::size_t size_bytes, std::size_t alignment = 64)
      : count_(count), size_bytes_(size_bytes), alignment_(alignment) {
    if (count == 0 || count >= nil_index) {
      throw std::invalid_argument("BufferPool: count must be in 1.." +
                                  std::to_string(nil_index - 1U) + ", got " +
                                  std::to_string(count));
    }
    if (size_bytes == 0) {
      throw std::invalid_argument("BufferPool: size_bytes must be > 0");
    }
    if (alignment == 0 || (alignment & (alignment - 1U)) != 0) {
      throw std::invalid_argument("BufferPool: alignment must be a power of two, got " +
                                  std::to_string(alignment));
    }
    if (size_bytes > std::numeric_limits<std::size_t>::max() - alignment) {
      throw std::invalid_argument("BufferPool: size_bytes too large");
    }
    stride_bytes_ = (size_bytes + alignment - 1U) & ~(alignment - 1U);
    if (stride_bytes_ > std::numeric_limits<std::size_t>::max() / count) {
      throw std::invalid_argument("BufferPool: count * size_bytes overflows");
    }
    const std::size_t total = stride_bytes_ * count;
    storage_.reset(static_cast<std::uint8_t*>(::operator new[](total, std::align_val_t{alignment})));
    storage_.get_deleter().alignment = alignment;
    std::memset(storage_.get(), 0, total);

    slots_ = std::make_unique<Slot[]>(count);
    // Initial stack: 0 on top, then 1, 2, ... so a fresh pool hands out 0, 1, 2, ...
    for (std::uint32_t i = 0; i < count; ++i) {
      slots_[i].next.store(i + 1U < count ? i + 1U : nil_index, std::memory_order_relaxed);
      slots_[i].in_use.store(false, std::memory_order_relaxed);
    }
    head_.store(pack(0U, 0U), std::memory_order_release);
    free_count_.store(count, std::memory_order_release);
  }

  BufferPool(const BufferPool&) = delete;
  BufferPool& operator=(const BufferPool&) = delete;
  BufferPool(BufferPool&&) = delete;
  BufferPool& operator=(BufferPool&&) = delete;
  ~BufferPool() = default;

  // A free buffer's index, or nullopt when every buffer is held.
  [[nodiscard]] std::optional<std::uint32_t> try_acquire() noexcept {
    std::uint64_t head = head_.load(std::memory_order_acquire);
    std::uint32_t index = nil_index;
    for (;;) {
      index = index_of(head);
      if (index == nil_index) {
        return std::nullopt;
      }
      // May be stale if another thread popped and pushed `index` meanwhile; the tag then differs
      // and the CAS below fails and reloads.
      const std::uint32_t next = slots_[index].next.load(std::memory_order_relaxed);
      if (head_.compare_exchange_weak(head, pack(next, tag_of(head) + 1U),
                                      std::memory_order_acq_rel, std::memory_order_acquire)) {
        break;
      }
    }
    slots_[index].in_use.store(true, std::memory_order_relaxed);
    free_count_.fetch_sub(1U, std::memory_order_relaxed);
    return index;
  }

  // Returns a held buffer to the pool. Returns false, and changes nothing, for an index out of
  // range or one that is not currently held (a double release).
  bool release(std::uint32_t index) noexcept {
    if (index >= count_) {
      return false;
    }
    if (!slots_[index].in_use.exchange(false, std::memory_order_acq_rel)) {
      return false;
    }
    // Count first so available() never undercounts below zero (a pop's decrement always
    // follows the increment of the push that made its index free).
    free_count_.fetch_add(1U, std::memory_order_relaxed);
    std::uint64_t head = head_.load(std::memory_order_relaxed);
    do {
      slots_[index].next.store(index_of(head), std::memory_order_relaxed);
    } while (!head_.compare_exchange_weak(head, pack(index, tag_of(head) + 1U),
                                          std::memory_order_release, std::memory_order_relaxed));
    return true;
  }

  // The bytes of buffer index (size_bytes() long, aligned to alignment()); empty when index is out
  // of range. Only the holder of index may touch the bytes.
  [[nodiscard]] std::span<std::uint8_t> buffer(std::uint32_t index) noexcept {
    if (index >= count_) {
      return {};
    }
    return {storage_.get() + static_cast<std::size_t>(index) * stride_bytes_, size_bytes_};
  }
  [[nodiscard]] std::span<const std::uint8_t> buffer(std::uint32_t index) const noexcept {
    if (index >= count_) {
      return {};
    }
    return {storage_.get() + static_cast<std::size_t>(index) * stride_bytes_, size_bytes_};
  }

  [[nodiscard]] std::uint32_t count() const noexcept { return count_; }
  [[nodiscard]] std::size_t buffer_size() const noexcept { return size_bytes_; }
  [[nodiscard]] std::size_t alignment() const noexcept { return alignment_; }
  // Number of free buffers; exact when no other thread is acquiring or releasing, otherwise a
  // snapshot that may already be stale.
  [[nodiscard]] std::uint32_t available() const noexcept {
    return free_count_.load(std::memory_order_relaxed);
  }

 private:
  static constexpr std::uint32_t nil_index = std::numeric_limits<std::uint32_t>::max();
  static_assert(std::atomic<std::uint64_t>::is_always_lock_free,
                "BufferPool needs a lock-free 64-bit atomic for its tagged head");

  static constexpr std::uint64_t pack(std::uint32_t index, std::uint32_t tag) noexcept {
    return (static_cast<std::uint64_t>(tag) << 32U) | index;
  }
  static constexpr std::uint32_t index_of(std::uint64_t head) noexcept {
    return static_cast<std::uint32_t>(head & 0xFFFFFFFFU);
  }
  static constexpr std::uint32_t tag_of(std::uint64_t head) noexcept {
    return static_cast<std::uint32_t>(head >> 32U);
  }

  using Slot = buffer_pool_detail::Slot;
  using AlignedDelete = buffer_pool_detail::AlignedDelete;

  std::uint32_t count_;
  std::size_t size_bytes_;
  std::size_t alignment_;
  std::size_t stride_bytes_ = 0;
  std::unique_ptr<std::uint8_t[], AlignedDelete> storage_;
  std::unique_ptr<Slot[]> slots_;
  alignas(64) std::atomic<std::uint64_t> head_{pack(nil_index, 0U)};
  alignas(64) std::atomic<std::uint32_t> free_count_{0};
};

}  // namespace vio::rt
