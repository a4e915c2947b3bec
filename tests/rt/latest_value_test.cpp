#include "vio/rt/latest_value.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <thread>
#include <vector>

#include "rt_test_support.hpp"
#include "vio/rt/clock.hpp"

namespace {

using vio::rt::LatestValue;

struct Odd {  // 13 bytes, not a multiple of 8: the last word is partial
  std::uint8_t bytes[13];
};
static_assert(LatestValue<Odd>::kWords == 2);
static_assert(LatestValue<std::uint64_t>::kWords == 1);

struct Pose {
  double t;
  double xyz[3];
  float q[4];
  std::int32_t flags;
};

TEST(LatestValue, StartsAtVersionZeroWithZeroValue) {
  LatestValue<Pose> lv;
  EXPECT_EQ(lv.version(), 0U);
  EXPECT_FALSE(lv.has_value());
  const Pose p = lv.read();
  EXPECT_EQ(p.t, 0.0);
  EXPECT_EQ(p.flags, 0);
}

TEST(LatestValue, InitialValueConstructor) {
  LatestValue<int> lv(42);
  EXPECT_EQ(lv.read(), 42);
  EXPECT_EQ(lv.version(), 0U);
}

TEST(LatestValue, PublishReadRoundTrip) {
  LatestValue<Pose> lv;
  for (int i = 1; i <= 5; ++i) {
    Pose p{};
    p.t = 0.5 * i;
    p.xyz[0] = i;
    p.xyz[1] = -i;
    p.xyz[2] = 3.25 * i;
    p.q[0] = 1.0F;
    p.q[3] = static_cast<float>(i);
    p.flags = i * 7;
    lv.publish(p);
    EXPECT_EQ(lv.version(), static_cast<std::uint64_t>(i));
    Pose out{};
    std::uint64_t version = 0;
    ASSERT_TRUE(lv.try_read(out, version));
    EXPECT_EQ(version, static_cast<std::uint64_t>(i));
    EXPECT_EQ(std::memcmp(&out, &p, sizeof p), 0);
    const Pose r = lv.read();
    EXPECT_EQ(r.flags, i * 7);
  }
}

TEST(LatestValue, PartialLastWordRoundTrips) {
  LatestValue<Odd> lv;
  Odd o{};
  for (std::uint8_t i = 0; i < 13; ++i) o.bytes[i] = static_cast<std::uint8_t>(0xA0U + i);
  lv.publish(o);
  const Odd r = lv.read();
  EXPECT_EQ(std::memcmp(r.bytes, o.bytes, sizeof o.bytes), 0);
}

TEST(LatestValue, TryReadWithNoAttemptsFailsAndLeavesOutputAlone) {
  LatestValue<int> lv;
  lv.publish(5);
  int out = -1;
  EXPECT_FALSE(lv.try_read(out, 0));
  EXPECT_EQ(out, -1);
  EXPECT_TRUE(lv.try_read(out, 1));
  EXPECT_EQ(out, 5);
}

// Every field is derived from one counter, so any torn copy is detected.
struct Sample {
  std::uint64_t n;
  std::uint64_t times3;
  std::uint64_t inverted;
  double half;
  std::uint32_t low;
  std::uint32_t high;
  std::uint64_t mixed;
};

Sample make_sample(std::uint64_t n) {
  Sample s{};
  s.n = n;
  s.times3 = n * 3;
  s.inverted = ~n;
  s.half = static_cast<double>(n) * 0.5;
  s.low = static_cast<std::uint32_t>(n);
  s.high = static_cast<std::uint32_t>(n >> 32);
  s.mixed = n * 0x9E3779B97F4A7C15ULL;
  return s;
}

bool consistent(const Sample& s) {
  const Sample e = make_sample(s.n);
  return std::memcmp(&s, &e, sizeof s) == 0;
}

// One writer publishing ~10^7 times (10^6 under TSan), two readers: every successful read is
// internally consistent, belongs to the version it reports, and versions never go backwards.
TEST(LatestValueStress, ReadersSeeOnlyConsistentMonotonicValues) {
  const std::uint64_t writes = vio::rt::test::kStressCount;
  LatestValue<Sample> lv;
  std::atomic<bool> done{false};
  constexpr int kReaders = 2;
  // Each reader's latest version seen; the writer waits a little for it after every burst (below).
  std::atomic<std::uint64_t> seen[kReaders] = {};
  struct alignas(64) ReaderStats {  // one cache line each: the readers must not false-share
    std::uint64_t reads = 0;
    std::uint64_t failed_tries = 0;
    std::uint64_t torn = 0;
    std::uint64_t version_mismatch = 0;
    std::uint64_t went_backwards = 0;
    std::uint64_t distinct = 0;
  };
  std::vector<ReaderStats> stats(kReaders);
  vio::rt::test::Stopwatch sw;

  std::vector<std::thread> readers;
  for (int r = 0; r < kReaders; ++r) {
    readers.emplace_back([&, r] {
      ReaderStats& st = stats[static_cast<std::size_t>(r)];
      std::uint64_t last = 0;
      bool last_round = false;
      while (!last_round) {
        last_round = done.load(std::memory_order_acquire);
        Sample s{};
        std::uint64_t version = 0;
        if (!lv.try_read(s, version)) {
          ++st.failed_tries;
          continue;
        }
        if (version == 0) continue;  // the initial all-zero value, before the first publish
        ++st.reads;
        if (!consistent(s)) ++st.torn;
        if (s.n != version) ++st.version_mismatch;
        if (version < last) ++st.went_backwards;
        if (version != last) {
          ++st.distinct;
          seen[r].store(version, std::memory_order_relaxed);
        }
        last = version;
      }
    });
  }

  // Publishes come back to back or with short uneven gaps (an empty loop of 0..120 iterations), so
  // readers both overlap writes constantly (exercising the torn-copy detection) and succeed often.
  // Every kBurst publishes the writer also gives the readers up to ~50 us (TSan: 500 us) to catch
  // up with its latest version, so that they check many distinct versions; the wait is bounded so
  // that an oversubscribed machine (a reader descheduled for a whole time slice) cannot stretch the
  // test, it only lowers the number of distinct versions seen.
  constexpr std::uint64_t kBurst = 1024;
  for (std::uint64_t i = 1; i <= writes; ++i) {
    lv.publish(make_sample(i));
    const auto gap = static_cast<int>(i & 15U) * 8;
    for (int k = 0; k < gap; ++k) asm volatile("" ::: "memory");
    if (i % kBurst == 0) {
      const std::int64_t give_up = vio::rt::monotonic_now_ns() + (vio::rt::test::kTsan ? 500 : 50) * vio::rt::kNsPerUs;
      for (auto& s_r : seen) {
        for (unsigned spin = 1; s_r.load(std::memory_order_relaxed) < i; ++spin) {
          asm volatile("" ::: "memory");
          if (spin % 64 == 0 && vio::rt::monotonic_now_ns() > give_up) break;
        }
      }
    }
  }
  done.store(true, std::memory_order_release);
  for (auto& t : readers) t.join();
  const double secs = sw.elapsed_s();

  std::uint64_t reads = 0;
  std::uint64_t distinct = 0;
  for (int r = 0; r < kReaders; ++r) {
    const ReaderStats& st = stats[static_cast<std::size_t>(r)];
    EXPECT_EQ(st.torn, 0U) << "reader " << r;
    EXPECT_EQ(st.version_mismatch, 0U) << "reader " << r;
    EXPECT_EQ(st.went_backwards, 0U) << "reader " << r;
    EXPECT_GT(st.reads, 0U) << "reader " << r;
    reads += st.reads;
    distinct += st.distinct;
    std::printf("[stress] LatestValue reader %d: %llu reads, %llu distinct versions, %llu failed tries\n", r,
                static_cast<unsigned long long>(st.reads), static_cast<unsigned long long>(st.distinct),
                static_cast<unsigned long long>(st.failed_tries));
  }
  std::printf("[stress] LatestValue: %llu writes, %llu reads in %.3f s\n", static_cast<unsigned long long>(writes),
              static_cast<unsigned long long>(reads), secs);
  EXPECT_GE(distinct, 50U);  // 10^4..10^5 on an idle machine; a floor that survives heavy load
  EXPECT_EQ(lv.version(), writes);
  EXPECT_TRUE(consistent(lv.read()));
  EXPECT_EQ(lv.read().n, writes);
}

}  // namespace
