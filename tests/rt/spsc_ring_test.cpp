#include "vio/rt/spsc_ring.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>

#include "rt_test_support.hpp"

namespace {

using vio::rt::SpscRing;
using vio::rt::test::Backoff;

static_assert(SpscRing<int, 8>::capacity() == 8);
static_assert(alignof(SpscRing<int, 8>) >= vio::rt::kCacheLineSize);
// Producer line + consumer line + at least one line of slots + trailing padding line.
static_assert(sizeof(SpscRing<char, 1>) >= 4 * vio::rt::kCacheLineSize);

TEST(SpscRing, StartsEmpty) {
  SpscRing<int, 4> q;
  EXPECT_TRUE(q.empty());
  EXPECT_EQ(q.size_approx(), 0U);
  EXPECT_EQ(q.front(), nullptr);
  int v = 0;
  EXPECT_FALSE(q.try_pop(v));
}

TEST(SpscRing, FillsToCapacityThenRefuses) {
  SpscRing<int, 8> q;
  for (int i = 0; i < 8; ++i) {
    ASSERT_TRUE(q.try_push(i)) << i;
    EXPECT_EQ(q.size_approx(), static_cast<std::size_t>(i + 1));
  }
  EXPECT_FALSE(q.try_push(99));
  EXPECT_FALSE(q.try_emplace(99));
  EXPECT_EQ(q.size_approx(), 8U);
  for (int i = 0; i < 8; ++i) {
    int v = -1;
    ASSERT_TRUE(q.try_pop(v));
    EXPECT_EQ(v, i);
  }
  EXPECT_TRUE(q.empty());
  int v = 0;
  EXPECT_FALSE(q.try_pop(v));
}

TEST(SpscRing, CapacityOne) {
  SpscRing<int, 1> q;
  for (int i = 0; i < 10; ++i) {
    ASSERT_TRUE(q.try_push(i));
    EXPECT_FALSE(q.try_push(i));
    int v = -1;
    ASSERT_TRUE(q.try_pop(v));
    EXPECT_EQ(v, i);
    EXPECT_FALSE(q.try_pop(v));
  }
}

TEST(SpscRing, WrapsAroundKeepingOrder) {
  SpscRing<std::uint32_t, 8> q;
  std::uint32_t next_in = 0;
  std::uint32_t next_out = 0;
  // Varying fill levels so that head and tail cross the slot boundary at every offset.
  for (int round = 0; round < 200; ++round) {
    const int pushes = 1 + round % 8;
    for (int i = 0; i < pushes; ++i) {
      if (!q.try_push(next_in)) break;
      ++next_in;
    }
    const int pops = 1 + (round * 5) % 7;
    for (int i = 0; i < pops; ++i) {
      std::uint32_t v = 0;
      if (!q.try_pop(v)) break;
      ASSERT_EQ(v, next_out);
      ++next_out;
    }
    ASSERT_EQ(q.size_approx(), next_in - next_out);
  }
  EXPECT_GT(next_in, 8U * 20);
}

TEST(SpscRing, FrontAndPop) {
  SpscRing<std::string, 4> q;
  ASSERT_TRUE(q.try_emplace(std::size_t{3}, 'x'));
  ASSERT_TRUE(q.try_emplace("hello"));
  std::string* f = q.front();
  ASSERT_NE(f, nullptr);
  EXPECT_EQ(*f, "xxx");
  f->append("!");  // front() gives mutable access
  std::string* again = q.front();
  ASSERT_NE(again, nullptr);
  EXPECT_EQ(*again, "xxx!");
  q.pop();
  std::string* second = q.front();
  ASSERT_NE(second, nullptr);
  EXPECT_EQ(*second, "hello");
  q.pop();
  EXPECT_EQ(q.front(), nullptr);
}

TEST(SpscRing, MoveOnlyType) {
  SpscRing<std::unique_ptr<int>, 4> q;
  ASSERT_TRUE(q.try_push(std::make_unique<int>(7)));
  ASSERT_TRUE(q.try_emplace(new int(8)));
  auto p = std::make_unique<int>(9);
  ASSERT_TRUE(q.try_push(std::move(p)));
  EXPECT_EQ(p, nullptr);
  std::unique_ptr<int> out;
  ASSERT_TRUE(q.try_pop(out));
  EXPECT_EQ(*out, 7);
  ASSERT_TRUE(q.try_pop(out));
  EXPECT_EQ(*out, 8);
  ASSERT_TRUE(q.try_pop(out));
  EXPECT_EQ(*out, 9);
  EXPECT_FALSE(q.try_pop(out));
  EXPECT_EQ(*out, 9);  // untouched on failure
}

struct Counted {
  static inline int live = 0;
  static inline int constructed = 0;
  int value;
  explicit Counted(int v) noexcept : value(v) {
    ++live;
    ++constructed;
  }
  Counted(const Counted& o) noexcept : value(o.value) {
    ++live;
    ++constructed;
  }
  Counted& operator=(const Counted&) noexcept = default;
  Counted& operator=(Counted&&) noexcept = default;
  ~Counted() { --live; }
};

TEST(SpscRing, DestructorDestroysItemsLeftInTheRing) {
  Counted::live = 0;
  Counted::constructed = 0;
  {
    SpscRing<Counted, 8> q;
    // Wrap first so the leftovers straddle the end of the storage.
    for (int i = 0; i < 6; ++i) ASSERT_TRUE(q.try_emplace(i));
    for (int i = 0; i < 6; ++i) q.pop();
    EXPECT_EQ(Counted::live, 0);
    for (int i = 0; i < 5; ++i) ASSERT_TRUE(q.try_emplace(100 + i));
    Counted out(0);
    ASSERT_TRUE(q.try_pop(out));
    EXPECT_EQ(out.value, 100);
    EXPECT_EQ(Counted::live, 5);  // 4 in the ring + `out`
  }
  EXPECT_EQ(Counted::live, 0);
  EXPECT_EQ(Counted::constructed, 12);  // nothing constructed that was not destroyed
}

struct ThrowsOnNegative {
  int v;
  explicit ThrowsOnNegative(int x) : v(x) {
    if (x < 0) throw std::invalid_argument("negative");
  }
};

TEST(SpscRing, ThrowingConstructorLeavesRingUnchanged) {
  SpscRing<ThrowsOnNegative, 2> q;
  ASSERT_TRUE(q.try_emplace(1));
  EXPECT_THROW(q.try_emplace(-1), std::invalid_argument);
  EXPECT_EQ(q.size_approx(), 1U);
  ASSERT_TRUE(q.try_emplace(2));
  ThrowsOnNegative* first = q.front();
  ASSERT_NE(first, nullptr);
  EXPECT_EQ(first->v, 1);
  q.pop();
  ThrowsOnNegative* second = q.front();
  ASSERT_NE(second, nullptr);
  EXPECT_EQ(second->v, 2);
}

// Two threads, >= 10^7 items (10^6 under TSan): every item arrives, exactly once, in order.
TEST(SpscRingStress, TwoThreadsOrderAndNoLoss) {
  const std::uint64_t n = vio::rt::test::kStressCount;
  // A large ring (512 KiB) moves many items per scheduling round when the machine is oversubscribed
  // (ctest -j, other builds), where a yield can cost a whole time slice; still ~150 wrap-arounds.
  auto q = std::make_unique<SpscRing<std::uint64_t, 65536>>();
  std::atomic<bool> consumer_ok{true};
  std::uint64_t received = 0;
  std::uint64_t checksum = 0;
  vio::rt::test::Stopwatch sw;

  std::thread consumer([&] {
    Backoff backoff;
    std::uint64_t expected = 0;
    while (expected < n) {
      std::uint64_t v = 0;
      if (!q->try_pop(v)) {
        backoff();
        continue;
      }
      backoff.reset();
      if (v != expected) {
        consumer_ok = false;
        break;
      }
      checksum += v;
      ++expected;
    }
    received = expected;
  });

  Backoff backoff;
  for (std::uint64_t i = 0; i < n; ++i) {
    while (!q->try_push(i)) {
      if (!consumer_ok.load(std::memory_order_relaxed)) break;
      backoff();
    }
    backoff.reset();
    if (!consumer_ok.load(std::memory_order_relaxed)) break;
  }
  consumer.join();
  const double secs = sw.elapsed_s();
  std::printf("[stress] SpscRing: %llu items in %.3f s (%.1f ns/item)\n", static_cast<unsigned long long>(n),
              secs, secs * 1e9 / static_cast<double>(n));

  EXPECT_TRUE(consumer_ok.load());
  EXPECT_EQ(received, n);
  EXPECT_EQ(checksum, n * (n - 1) / 2);
  EXPECT_TRUE(q->empty());
}

// A payload wider than a word, consumed through front()/pop(): no torn elements.
struct Wide {
  std::uint64_t seq;
  std::uint64_t a;
  std::uint64_t b;
  std::uint64_t c;
};

TEST(SpscRingStress, TwoThreadsWidePayloadViaFront) {
  const std::uint64_t n = vio::rt::test::kStressCount / 10;
  auto q = std::make_unique<SpscRing<Wide, 4096>>();
  std::atomic<std::uint64_t> bad{0};
  std::thread consumer([&] {
    Backoff backoff;
    for (std::uint64_t expected = 0; expected < n;) {
      const Wide* w = q->front();
      if (w == nullptr) {
        backoff();
        continue;
      }
      backoff.reset();
      if (w->seq != expected || w->a != expected * 3 || w->b != ~expected || w->c != (expected ^ 0x5555U)) {
        bad.fetch_add(1, std::memory_order_relaxed);
      }
      q->pop();
      ++expected;
    }
  });
  Backoff backoff;
  for (std::uint64_t i = 0; i < n; ++i) {
    while (!q->try_push(Wide{i, i * 3, ~i, i ^ 0x5555U})) backoff();
    backoff.reset();
  }
  consumer.join();
  EXPECT_EQ(bad.load(), 0U);
  EXPECT_TRUE(q->empty());
}

}  // namespace
