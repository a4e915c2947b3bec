#pragma once
// LatencyHistogram: a fixed-size, lock-free, log-linear histogram (HdrHistogram-like) for latencies.
//
// Recording (any thread, including real-time ones) is a handful of relaxed fetch_adds on
// preallocated counters: no locks, no allocation, no system calls. Readers (non-RT threads) compute
// count, min, max, mean and percentiles while recording goes on.
//
// Buckets. Values are int64 (by convention nanoseconds). With S = 2^SubBucketBits:
//   * values 0 .. 2S-1 each have a bucket of width 1 (exact);
//   * above that every power-of-two range [2^e, 2^(e+1)) is split into S equal buckets of width
//     2^(e - SubBucketBits).
// A bucket's width is therefore at most 1/S of its lowest value: the relative resolution is 2^-B
// (B = 6: 1.6 %, B = 7: 0.8 %). Bucket index: shift = max(0, floor(log2 v) - B);
// index = shift * S + (v >> shift), which is contiguous across octaves.
// The default LatencyHistogram (B = 6, values up to 100 s in ns) has 2,048 buckets, 16 KiB.
// Negative values are recorded as 0; values above the trackable maximum land in the last bucket
// (and are counted in overflow()); min() and max() keep the exact recorded extremes regardless.
//
// Percentiles are reported as the highest value of the bucket that holds the requested rank,
// clamped to [min(), max()]: never below the true sample, at most one bucket width (<= 2^-B
// relative) above it. percentile(p) uses the nearest-rank definition: the smallest recorded value
// v such that at least p % of the samples are <= v.
//
// Consistency. Each counter is exact; a reader running concurrently with recorders sees every
// counter at some point during its scan, so a percentile is that of a set of samples between the
// ones recorded before the call and those recorded before it returns. count() may differ slightly
// from the sum of the buckets while recording is in progress.
// reset() is approximate when recorders are active: a record() that overlaps it may survive in part
// (say its bucket increment but not its count, or the other way round). It is exact when no thread
// records concurrently; a reader that needs per-interval numbers should prefer recording into one
// of two histograms and swapping, or subtract snapshots.
#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

#include "vio/rt/cache_line.hpp"

namespace vio::rt {

template <unsigned SubBucketBits = 6, std::int64_t MaxValue = 100'000'000'000>
class BasicLatencyHistogram {
  static_assert(SubBucketBits >= 1 && SubBucketBits <= 16, "SubBucketBits out of range");
  static_assert(MaxValue >= (std::int64_t{2} << SubBucketBits), "MaxValue must exceed the linear range");
  static_assert(std::atomic<std::uint64_t>::is_always_lock_free && std::atomic<std::int64_t>::is_always_lock_free,
                "LatencyHistogram needs lock-free 64-bit atomics");

 public:
  static constexpr std::int64_t kSubBuckets = std::int64_t{1} << SubBucketBits;
  // Highest octave exponent that MaxValue needs, and the largest shift used.
  static constexpr int kMaxExponent = static_cast<int>(std::bit_width(static_cast<std::uint64_t>(MaxValue))) - 1;
  static constexpr int kMaxShift = kMaxExponent - static_cast<int>(SubBucketBits);
  static constexpr std::size_t kBucketCount = static_cast<std::size_t>((kMaxShift + 2) * kSubBuckets);
  static constexpr double kRelativeResolution = 1.0 / static_cast<double>(kSubBuckets);

  struct Summary {
    std::uint64_t count = 0;
    std::int64_t p50 = 0;
    std::int64_t p99 = 0;
    std::int64_t p999 = 0;
    std::int64_t max = 0;
  };

  BasicLatencyHistogram() noexcept { reset(); }
  BasicLatencyHistogram(const BasicLatencyHistogram&) = delete;
  BasicLatencyHistogram& operator=(const BasicLatencyHistogram&) = delete;

  // ---- recording (RT-safe) ---------------------------------------------------------------------

  void record(std::int64_t value) noexcept {
    if (value < 0) value = 0;
    const std::size_t idx = bucket_index(value);
    if (value > highest_trackable()) overflow_.fetch_add(1, std::memory_order_relaxed);
    buckets_[idx].fetch_add(1, std::memory_order_relaxed);
    sum_.fetch_add(static_cast<std::uint64_t>(value), std::memory_order_relaxed);
    count_.fetch_add(1, std::memory_order_relaxed);
    // Lock-free (not wait-free) extremes: the CAS loop only spins while other recorders keep
    // setting new extremes, which stops quickly.
    std::int64_t cur = max_.load(std::memory_order_relaxed);
    while (value > cur && !max_.compare_exchange_weak(cur, value, std::memory_order_relaxed)) {
    }
    cur = min_.load(std::memory_order_relaxed);
    while (value < cur && !min_.compare_exchange_weak(cur, value, std::memory_order_relaxed)) {
    }
  }

  // ---- reading (non-RT) ------------------------------------------------------------------------

  std::uint64_t count() const noexcept { return count_.load(std::memory_order_relaxed); }
  std::uint64_t overflow() const noexcept { return overflow_.load(std::memory_order_relaxed); }
  // 0 when empty.
  std::int64_t max() const noexcept {
    const std::int64_t v = max_.load(std::memory_order_relaxed);
    return v < 0 ? 0 : v;
  }
  std::int64_t min() const noexcept {
    const std::int64_t v = min_.load(std::memory_order_relaxed);
    return v == std::numeric_limits<std::int64_t>::max() ? 0 : v;
  }
  // Exact (from the running sum, not the buckets); 0 when empty.
  double mean() const noexcept {
    const std::uint64_t n = count();
    if (n == 0) return 0.0;
    return static_cast<double>(sum_.load(std::memory_order_relaxed)) / static_cast<double>(n);
  }

  // p in [0, 100]. 0 when empty.
  std::int64_t percentile(double p) const noexcept {
    std::int64_t out = 0;
    percentiles(&p, &out, 1);
    return out;
  }

  // Several percentiles from one pass over the buckets; `ps` must be ascending.
  void percentiles(const double* ps, std::int64_t* out, std::size_t n) const noexcept {
    std::uint64_t total = 0;
    for (const auto& b : buckets_) total += b.load(std::memory_order_relaxed);
    if (n == 0) return;
    if (total == 0) {
      std::fill(out, out + n, std::int64_t{0});
      return;
    }
    const std::int64_t lo = min();
    const std::int64_t hi = std::max(lo, max());
    const bool overflowed = overflow() != 0;
    std::size_t k = 0;
    std::uint64_t cum = 0;
    for (std::size_t i = 0; i < kBucketCount && k < n; ++i) {
      cum += buckets_[i].load(std::memory_order_relaxed);
      // The last bucket also holds the out-of-range values, whose only known bound is max().
      const std::int64_t top = (i == kBucketCount - 1 && overflowed) ? hi : bucket_highest(i);
      while (k < n && cum >= rank_of(ps[k], total)) out[k++] = std::clamp(top, lo, hi);
    }
    // Buckets changed under us (a concurrent reset): report the maximum for the remaining ranks.
    for (; k < n; ++k) out[k] = hi;
  }

  Summary summary() const noexcept {
    static constexpr double kPs[3] = {50.0, 99.0, 99.9};
    std::int64_t v[3] = {};
    Summary s;
    s.count = count();
    percentiles(kPs, v, 3);
    s.p50 = v[0];
    s.p99 = v[1];
    s.p999 = v[2];
    s.max = max();
    return s;
  }

  // Approximate while recorders are active; see the header comment.
  void reset() noexcept {
    for (auto& b : buckets_) b.store(0, std::memory_order_relaxed);
    count_.store(0, std::memory_order_relaxed);
    sum_.store(0, std::memory_order_relaxed);
    overflow_.store(0, std::memory_order_relaxed);
    max_.store(-1, std::memory_order_relaxed);
    min_.store(std::numeric_limits<std::int64_t>::max(), std::memory_order_relaxed);
  }

  // ---- bucket geometry (static, for tests and exporters) ---------------------------------------

  static constexpr std::size_t bucket_index(std::int64_t value) noexcept {
    if (value < 0) value = 0;
    const std::int64_t v = std::min(value, highest_trackable());
    const int e = static_cast<int>(std::bit_width(static_cast<std::uint64_t>(v))) - 1;  // -1 for v == 0
    const int shift = std::max(0, e - static_cast<int>(SubBucketBits));
    return static_cast<std::size_t>(static_cast<std::int64_t>(shift) * kSubBuckets + (v >> shift));
  }
  static constexpr std::int64_t bucket_lowest(std::size_t i) noexcept {
    const auto ii = static_cast<std::int64_t>(i);
    if (ii < 2 * kSubBuckets) return ii;
    const std::int64_t shift = ii / kSubBuckets - 1;
    return (ii - shift * kSubBuckets) << shift;
  }
  static constexpr std::int64_t bucket_highest(std::size_t i) noexcept {
    const auto ii = static_cast<std::int64_t>(i);
    if (ii < 2 * kSubBuckets) return ii;
    const std::int64_t shift = ii / kSubBuckets - 1;
    return ((ii - shift * kSubBuckets + 1) << shift) - 1;
  }
  // The largest value with a bucket of its own (>= MaxValue).
  static constexpr std::int64_t highest_trackable() noexcept {
    return ((std::int64_t{2} * kSubBuckets) << kMaxShift) - 1;
  }
  static constexpr std::size_t bucket_count() noexcept { return kBucketCount; }
  std::uint64_t bucket_value(std::size_t i) const noexcept { return buckets_[i].load(std::memory_order_relaxed); }

 private:
  static std::uint64_t rank_of(double p, std::uint64_t total) noexcept {
    const double clamped = std::clamp(p, 0.0, 100.0);
    const auto r = static_cast<std::uint64_t>(std::ceil(clamped / 100.0 * static_cast<double>(total)));
    return std::clamp<std::uint64_t>(r, 1, total);
  }

  // Totals first (one line, written by every record), then the buckets.
  alignas(kCacheLineSize) std::atomic<std::uint64_t> count_{0};
  std::atomic<std::uint64_t> sum_{0};
  std::atomic<std::uint64_t> overflow_{0};
  std::atomic<std::int64_t> max_{-1};
  std::atomic<std::int64_t> min_{std::numeric_limits<std::int64_t>::max()};
  alignas(kCacheLineSize) std::array<std::atomic<std::uint64_t>, kBucketCount> buckets_{};
};

static_assert(BasicLatencyHistogram<>::bucket_count() == 2048);
static_assert(BasicLatencyHistogram<>::highest_trackable() >= 100'000'000'000);

// 1.6 % resolution, 0 .. ~137 s of nanoseconds, 16 KiB.
using LatencyHistogram = BasicLatencyHistogram<>;

}  // namespace vio::rt
