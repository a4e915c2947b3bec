#pragma once
// LatestValue<T>: a one-writer / many-reader "latest value" channel (a seqlock).
//
// The writer never waits: publish() is a fixed number of stores (wait-free). Readers never block
// the writer; a reader that overlaps a publish retries. Nothing allocates.
//
// Why the payload is copied word by word through std::atomic<uint64_t>: the classic seqlock copies
// the payload with plain loads while the writer may be storing to it. In C++ that is a data race,
// i.e. undefined behaviour, even though the sequence check discards the torn copy afterwards, and
// ThreadSanitizer reports it. H.-J. Boehm, "Can seqlocks get along with programming language memory
// models?" (MSPC 2012) shows the portable fix used here: make every payload word an atomic accessed
// with memory_order_relaxed (on x86-64 and AArch64 those are plain MOV / LDR / STR, so it costs
// nothing), and order them against the sequence counter with fences:
//
//   writer                                     reader
//   s = seq (relaxed; only we write it)        s1 = seq.load(acquire)       -- (R1)
//   seq.store(s + 1, relaxed)   -- odd: busy   if s1 is odd: retry
//   atomic_thread_fence(release) -- (W1)       words[i].load(relaxed) ...
//   words[i].store(x, relaxed) ...             atomic_thread_fence(acquire) -- (R2)
//   seq.store(s + 2, release)   -- (W2)        s2 = seq.load(relaxed)
//                                              if s1 != s2: retry, else the copy is consistent
//
// (W2)/(R1): a reader that sees the even value s + 2 sees every word of that publish.
// (W1)/(R2): if a reader's relaxed word load saw any store of a *later* publish, the fence pair makes
// that publish's odd store to seq visible to the reader's second seq load, so s2 != s1 and the torn
// copy is discarded. This is Boehm's "fence" variant (his section 5, the one he recommends).
//
// ThreadSanitizer does not model stand-alone fences (GCC says so with -Wtsan), so under TSan the same
// protocol is expressed without fences: payload stores use release and payload loads use acquire,
// which gives the same two guarantees (a reader that reads a word of a newer publish synchronises
// with it and then must see its odd seq). That variant is also correct, only slightly slower on
// AArch64, and lets TSan check the real synchronisation rather than a stand-in.
//
// The version is the number of completed publishes (0 before the first). It only increases, and a
// successful read returns the version its copy belongs to.
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>

#include "vio/rt/cache_line.hpp"
#include "vio/rt/cpu_relax.hpp"

#if defined(__SANITIZE_THREAD__)
#define VIO_RT_SEQLOCK_NO_FENCES 1
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define VIO_RT_SEQLOCK_NO_FENCES 1
#endif
#endif

namespace vio::rt {

template <class T>
class LatestValue {
  static_assert(std::is_trivially_copyable_v<T>, "LatestValue<T>: T must be trivially copyable");
  static_assert(std::atomic<std::uint64_t>::is_always_lock_free, "LatestValue needs lock-free 64-bit atomics");

 public:
  using value_type = T;
  static constexpr std::size_t kWords = (sizeof(T) + sizeof(std::uint64_t) - 1) / sizeof(std::uint64_t);
  static constexpr int kDefaultReadAttempts = 64;

  LatestValue() noexcept = default;
  // Starts with `initial` at version 0.
  explicit LatestValue(const T& initial) noexcept { store_words(initial); }
  LatestValue(const LatestValue&) = delete;
  LatestValue& operator=(const LatestValue&) = delete;

  // Writer only (one thread at a time). Wait-free.
  void publish(const T& v) noexcept {
    const std::uint64_t s = seq_.load(std::memory_order_relaxed);
    seq_.store(s + 1, std::memory_order_relaxed);  // odd: a write is in progress
#if !defined(VIO_RT_SEQLOCK_NO_FENCES)
    std::atomic_thread_fence(std::memory_order_release);  // (W1)
#endif
    store_words(v);
    seq_.store(s + 2, std::memory_order_release);  // (W2) even: consistent again
  }

  // Any number of reader threads. Makes at most `attempts` tries; returns false (leaving `out`
  // untouched) if every try overlapped a publish.
  bool try_read(T& out, std::uint64_t& version, int attempts = kDefaultReadAttempts) const noexcept {
    std::array<std::uint64_t, kWords> buf;
    for (int i = 0; i < attempts; ++i) {
      const std::uint64_t s1 = seq_.load(std::memory_order_acquire);  // (R1)
      if ((s1 & 1U) != 0) {
        cpu_relax();
        continue;
      }
      for (std::size_t w = 0; w < kWords; ++w) buf[w] = words_[w].load(kWordLoadOrder);
#if !defined(VIO_RT_SEQLOCK_NO_FENCES)
      std::atomic_thread_fence(std::memory_order_acquire);  // (R2)
#endif
      const std::uint64_t s2 = seq_.load(std::memory_order_relaxed);
      if (s1 == s2) {
        std::memcpy(static_cast<void*>(&out), buf.data(), sizeof(T));
        version = s1 / 2;
        return true;
      }
      cpu_relax();
    }
    return false;
  }

  bool try_read(T& out, int attempts = kDefaultReadAttempts) const noexcept {
    std::uint64_t version = 0;
    return try_read(out, version, attempts);
  }

  // Spins until it gets a consistent copy. Lock-free, not wait-free: a reader can only be starved by
  // a writer publishing back to back faster than one copy of T takes.
  T read() const noexcept
    requires std::is_default_constructible_v<T>
  {
    T out;
    std::uint64_t version = 0;
    while (!try_read(out, version)) {
    }
    return out;
  }

  // Number of completed publishes (a publish in progress is not counted).
  std::uint64_t version() const noexcept { return seq_.load(std::memory_order_acquire) / 2; }
  bool has_value() const noexcept { return version() != 0; }

 private:
#if defined(VIO_RT_SEQLOCK_NO_FENCES)
  static constexpr std::memory_order kWordLoadOrder = std::memory_order_acquire;
  static constexpr std::memory_order kWordStoreOrder = std::memory_order_release;
#else
  static constexpr std::memory_order kWordLoadOrder = std::memory_order_relaxed;
  static constexpr std::memory_order kWordStoreOrder = std::memory_order_relaxed;
#endif

  void store_words(const T& v) noexcept {
    std::array<std::uint64_t, kWords> buf{};
    std::memcpy(buf.data(), static_cast<const void*>(&v), sizeof(T));
    for (std::size_t w = 0; w < kWords; ++w) words_[w].store(buf[w], kWordStoreOrder);
  }

  // The counter and the payload share cache lines on purpose: a reader needs all of them anyway.
  alignas(kCacheLineSize) std::atomic<std::uint64_t> seq_{0};
  std::atomic<std::uint64_t> words_[kWords];  // value-initialised (zero) by std::atomic's constructor
};

}  // namespace vio::rt
