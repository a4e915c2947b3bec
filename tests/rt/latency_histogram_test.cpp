#include "vio/rt/latency_histogram.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <random>
#include <thread>
#include <vector>

#include "rt_test_support.hpp"

namespace {

using vio::rt::BasicLatencyHistogram;
using vio::rt::LatencyHistogram;

TEST(LatencyHistogram, BucketGeometryIsContiguousAndWithinResolution) {
  using H = LatencyHistogram;
  EXPECT_EQ(H::bucket_lowest(0), 0);
  for (std::size_t i = 0; i + 1 < H::bucket_count(); ++i) {
    ASSERT_EQ(H::bucket_highest(i) + 1, H::bucket_lowest(i + 1)) << i;
    const std::int64_t lo = H::bucket_lowest(i);
    const std::int64_t width = H::bucket_highest(i) - lo + 1;
    ASSERT_GE(width, 1);
    // Width <= lowest / 2^B (or 1 in the linear range).
    ASSERT_LE(width, std::max<std::int64_t>(1, lo / H::kSubBuckets)) << i;
    ASSERT_EQ(H::bucket_index(lo), i);
    ASSERT_EQ(H::bucket_index(H::bucket_highest(i)), i);
  }
  EXPECT_EQ(H::bucket_highest(H::bucket_count() - 1), H::highest_trackable());
  EXPECT_GE(H::highest_trackable(), 100'000'000'000);
  EXPECT_EQ(H::bucket_index(H::highest_trackable() + 12345), H::bucket_count() - 1);
  EXPECT_EQ(H::bucket_index(-5), 0U);
}

TEST(LatencyHistogram, CustomGeometry) {
  using H = BasicLatencyHistogram<4, 1'000'000>;  // 6.25 % resolution up to ~1 ms of ns
  EXPECT_EQ(H::kSubBuckets, 16);
  EXPECT_GE(H::highest_trackable(), 1'000'000);
  for (std::int64_t v : {0, 1, 31, 32, 33, 1000, 999'999}) {
    const std::size_t i = H::bucket_index(v);
    EXPECT_LE(H::bucket_lowest(i), v);
    EXPECT_GE(H::bucket_highest(i), v);
  }
}

TEST(LatencyHistogram, EmptyReportsZeros) {
  auto h = std::make_unique<LatencyHistogram>();
  EXPECT_EQ(h->count(), 0U);
  EXPECT_EQ(h->min(), 0);
  EXPECT_EQ(h->max(), 0);
  EXPECT_EQ(h->mean(), 0.0);
  EXPECT_EQ(h->percentile(50), 0);
  const auto s = h->summary();
  EXPECT_EQ(s.count, 0U);
  EXPECT_EQ(s.p99, 0);
}

TEST(LatencyHistogram, ExactInLinearRange) {
  auto h = std::make_unique<LatencyHistogram>();
  for (int v = 1; v <= 100; ++v) h->record(v);
  EXPECT_EQ(h->count(), 100U);
  EXPECT_EQ(h->min(), 1);
  EXPECT_EQ(h->max(), 100);
  EXPECT_DOUBLE_EQ(h->mean(), 50.5);
  EXPECT_EQ(h->percentile(50), 50);
  EXPECT_EQ(h->percentile(99), 99);
  EXPECT_EQ(h->percentile(100), 100);
  EXPECT_EQ(h->percentile(0), 1);
  EXPECT_EQ(h->percentile(0.5), 1);
}

// Percentiles of log-uniform samples (1 us .. 1 s in ns) against a sorted reference: never below
// the true nearest-rank value, at most one bucket width (2^-B relative) above.
TEST(LatencyHistogram, PercentilesMatchSortedReferenceWithinResolution) {
  auto h = std::make_unique<LatencyHistogram>();
  std::mt19937_64 rng(1234);
  std::uniform_real_distribution<double> log_dist(std::log(1e3), std::log(1e9));
  std::vector<std::int64_t> ref;
  const int n = 200'000;
  ref.reserve(n);
  for (int i = 0; i < n; ++i) {
    const auto v = static_cast<std::int64_t>(std::exp(log_dist(rng)));
    ref.push_back(v);
    h->record(v);
  }
  std::sort(ref.begin(), ref.end());
  EXPECT_EQ(h->count(), static_cast<std::uint64_t>(n));
  EXPECT_EQ(h->min(), ref.front());
  EXPECT_EQ(h->max(), ref.back());

  for (double p : {0.0, 0.1, 1.0, 10.0, 25.0, 50.0, 75.0, 90.0, 99.0, 99.9, 99.99, 100.0}) {
    const auto rank = std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(p / 100.0 * n)));
    const std::int64_t truth = ref[rank - 1];
    const std::int64_t got = h->percentile(p);
    EXPECT_GE(got, truth) << "p" << p;
    EXPECT_LE(static_cast<double>(got), static_cast<double>(truth) * (1.0 + LatencyHistogram::kRelativeResolution) + 1)
        << "p" << p;
  }
  EXPECT_EQ(h->percentile(100), ref.back());

  double sum = 0;
  for (auto v : ref) sum += static_cast<double>(v);
  EXPECT_NEAR(h->mean(), sum / n, 1e-6 * sum / n);

  const auto s = h->summary();
  EXPECT_EQ(s.count, static_cast<std::uint64_t>(n));
  EXPECT_EQ(s.p50, h->percentile(50));
  EXPECT_EQ(s.p99, h->percentile(99));
  EXPECT_EQ(s.p999, h->percentile(99.9));
  EXPECT_EQ(s.max, ref.back());
  EXPECT_LE(s.p50, s.p99);
  EXPECT_LE(s.p99, s.p999);
  EXPECT_LE(s.p999, s.max);
}

TEST(LatencyHistogram, NegativeClampsToZeroAndOverflowIsCounted) {
  auto h = std::make_unique<LatencyHistogram>();
  h->record(-10);
  EXPECT_EQ(h->min(), 0);
  const std::int64_t huge = 1'000'000'000'000;  // 1000 s: beyond the trackable range
  h->record(huge);
  EXPECT_EQ(h->overflow(), 1U);
  EXPECT_EQ(h->max(), huge);
  EXPECT_EQ(h->percentile(100), huge);  // clamped to the exact max, not the bucket edge
  EXPECT_EQ(h->count(), 2U);
}

TEST(LatencyHistogram, ResetClearsEverything) {
  auto h = std::make_unique<LatencyHistogram>();
  for (int i = 0; i < 1000; ++i) h->record(i * 1000);
  h->reset();
  EXPECT_EQ(h->count(), 0U);
  EXPECT_EQ(h->max(), 0);
  EXPECT_EQ(h->min(), 0);
  EXPECT_EQ(h->percentile(99), 0);
  std::uint64_t in_buckets = 0;
  for (std::size_t i = 0; i < LatencyHistogram::bucket_count(); ++i) in_buckets += h->bucket_value(i);
  EXPECT_EQ(in_buckets, 0U);
  h->record(777);
  EXPECT_EQ(h->min(), 777);
  EXPECT_EQ(h->max(), 777);
}

// Two recorders, one reader polling summaries: totals are exact after join, and every snapshot the
// reader saw was sane (count monotonic, percentiles ordered and within [min, max]).
TEST(LatencyHistogramStress, ConcurrentRecordAndRead) {
  const std::uint64_t per_thread = vio::rt::test::kStressCount / 2;
  auto h = std::make_unique<LatencyHistogram>();
  std::atomic<int> running{2};
  std::atomic<std::uint64_t> reader_errors{0};
  std::uint64_t snapshots = 0;
  vio::rt::test::Stopwatch sw;

  auto recorder = [&](std::uint64_t seed) {
    // Deterministic values 1000 .. 1000 + 2^20 - 1 so the expected sum is known.
    for (std::uint64_t i = 0; i < per_thread; ++i) {
      h->record(static_cast<std::int64_t>(1000 + ((i * 2654435761U + seed) & 0xFFFFFU)));
    }
    running.fetch_sub(1, std::memory_order_release);
  };
  std::thread r1(recorder, 1);
  std::thread r2(recorder, 7);
  std::thread reader([&] {
    std::uint64_t last_count = 0;
    while (running.load(std::memory_order_acquire) > 0) {
      const auto s = h->summary();
      const std::int64_t lo = h->min();
      if (s.count < last_count) reader_errors.fetch_add(1);
      if (s.count > 0 && !(s.p50 <= s.p99 && s.p99 <= s.p999)) reader_errors.fetch_add(1);
      if (s.count > 0 && (s.p50 < lo || s.p999 > s.max)) reader_errors.fetch_add(1);
      last_count = s.count;
      ++snapshots;
    }
  });
  r1.join();
  r2.join();
  reader.join();
  const double secs = sw.elapsed_s();
  std::printf("[stress] LatencyHistogram: %llu records from 2 threads, %llu reader snapshots in %.3f s\n",
              static_cast<unsigned long long>(2 * per_thread), static_cast<unsigned long long>(snapshots), secs);

  EXPECT_EQ(reader_errors.load(), 0U);
  EXPECT_EQ(h->count(), 2 * per_thread);
  std::uint64_t in_buckets = 0;
  for (std::size_t i = 0; i < LatencyHistogram::bucket_count(); ++i) in_buckets += h->bucket_value(i);
  EXPECT_EQ(in_buckets, 2 * per_thread);
  long double expected_sum = 0;
  for (std::uint64_t seed : {1ULL, 7ULL}) {
    for (std::uint64_t i = 0; i < per_thread; ++i) {
      expected_sum += static_cast<long double>(1000 + ((i * 2654435761U + seed) & 0xFFFFFU));
    }
  }
  EXPECT_NEAR(h->mean(), static_cast<double>(expected_sum / static_cast<long double>(2 * per_thread)), 1e-6);
  EXPECT_GE(h->min(), 1000);
  EXPECT_LE(h->max(), 1000 + 0xFFFFF);
}

}  // namespace
