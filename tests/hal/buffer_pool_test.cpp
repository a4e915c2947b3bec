// rt::BufferPool: construction checks, exhaustion, release/reuse, alignment, refusal of bogus
// releases, and two-thread stress tests (one acquiring and one releasing thread; both threads
// doing both) checking that no index is ever held twice and buffer contents cross threads intact.
#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <cstdint>
#include <cstring>
#include <memory>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

#include "vio/rt/buffer_pool.hpp"

namespace vio::rt {
namespace {

TEST(BufferPool, RejectsBadConstructionArguments) {
  EXPECT_THROW(BufferPool(0, 16), std::invalid_argument);
  EXPECT_THROW(BufferPool(4, 0), std::invalid_argument);
  EXPECT_THROW(BufferPool(4, 16, 0), std::invalid_argument);
  EXPECT_THROW(BufferPool(4, 16, 48), std::invalid_argument);
  try {
    BufferPool p(4, 16, 3);
    FAIL() << "alignment 3 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("alignment"), std::string::npos) << e.what();
  }
}

TEST(BufferPool, HandsOutEveryBufferOnceThenRunsDry) {
  BufferPool pool(5, 100);
  EXPECT_EQ(pool.count(), 5U);
  EXPECT_EQ(pool.available(), 5U);
  std::set<std::uint32_t> got;
  for (int i = 0; i < 5; ++i) {
    const auto index = pool.try_acquire();
    ASSERT_TRUE(index.has_value());
    EXPECT_LT(*index, 5U);
    EXPECT_TRUE(got.insert(*index).second) << "index " << *index << " handed out twice";
  }
  EXPECT_EQ(pool.available(), 0U);
  EXPECT_FALSE(pool.try_acquire().has_value());
  EXPECT_FALSE(pool.try_acquire().has_value());
}

TEST(BufferPool, ReleasedBufferIsReusedWithItsContents) {
  BufferPool pool(3, 32);
  const auto a = pool.try_acquire();
  const auto b = pool.try_acquire();
  const auto c = pool.try_acquire();
  ASSERT_TRUE(a && b && c);
  ASSERT_FALSE(pool.try_acquire());
  std::memset(pool.buffer(*b).data(), 0xAB, pool.buffer_size());
  EXPECT_TRUE(pool.release(*b));
  EXPECT_EQ(pool.available(), 1U);
  const auto again = pool.try_acquire();
  ASSERT_TRUE(again.has_value());
  EXPECT_EQ(*again, *b);
  for (std::uint8_t byte : pool.buffer(*again)) {
    ASSERT_EQ(byte, 0xAB);
  }
}

TEST(BufferPool, RefusesOutOfRangeAndDoubleRelease) {
  BufferPool pool(2, 8);
  EXPECT_FALSE(pool.release(0)) << "never acquired";
  EXPECT_FALSE(pool.release(2));
  EXPECT_FALSE(pool.release(0xFFFFFFFFU));
  EXPECT_EQ(pool.available(), 2U);
  const auto a = pool.try_acquire();
  ASSERT_TRUE(a);
  EXPECT_TRUE(pool.release(*a));
  EXPECT_FALSE(pool.release(*a)) << "double release";
  EXPECT_EQ(pool.available(), 2U);
  // The list is intact: exactly two distinct buffers come out.
  const auto x = pool.try_acquire();
  const auto y = pool.try_acquire();
  ASSERT_TRUE(x && y);
  EXPECT_NE(*x, *y);
  EXPECT_FALSE(pool.try_acquire());
}

TEST(BufferPool, BuffersAreAlignedSizedZeroedAndDisjoint) {
  for (const std::size_t alignment : {std::size_t{1}, std::size_t{64}, std::size_t{4096}}) {
    BufferPool pool(4, 1000, alignment);
    EXPECT_EQ(pool.alignment(), alignment);
    std::vector<std::span<std::uint8_t>> spans;
    for (std::uint32_t i = 0; i < 4; ++i) {
      const auto s = pool.buffer(i);
      ASSERT_EQ(s.size(), 1000U);
      EXPECT_EQ(reinterpret_cast<std::uintptr_t>(s.data()) % alignment, 0U)
          << "buffer " << i << " alignment " << alignment;
      for (std::uint8_t byte : s) {
        ASSERT_EQ(byte, 0);
      }
      spans.push_back(s);
    }
    for (std::size_t i = 0; i < spans.size(); ++i) {
      for (std::size_t j = i + 1; j < spans.size(); ++j) {
        const auto* lo = spans[i].data() < spans[j].data() ? &spans[i] : &spans[j];
        const auto* hi = lo == &spans[i] ? &spans[j] : &spans[i];
        EXPECT_LE(lo->data() + lo->size(), hi->data()) << "buffers " << i << " and " << j;
      }
    }
    EXPECT_TRUE(pool.buffer(4).empty());
    const BufferPool& cpool = pool;
    EXPECT_EQ(cpool.buffer(3).data(), spans[3].data());
    EXPECT_TRUE(cpool.buffer(99).empty());
  }
}

// Bounded SPSC queue of indices between the two stress threads (test scaffolding only).
class IndexQueue {
 public:
  bool push(std::uint32_t v) {
    const std::uint64_t t = tail_.load(std::memory_order_relaxed);
    if (t - head_.load(std::memory_order_acquire) == slots_.size()) {
      return false;
    }
    slots_[t % slots_.size()] = v;
    tail_.store(t + 1U, std::memory_order_release);
    return true;
  }
  bool pop(std::uint32_t& v) {
    const std::uint64_t h = head_.load(std::memory_order_relaxed);
    if (h == tail_.load(std::memory_order_acquire)) {
      return false;
    }
    v = slots_[h % slots_.size()];
    head_.store(h + 1U, std::memory_order_release);
    return true;
  }

 private:
  std::array<std::uint32_t, 16> slots_{};
  std::atomic<std::uint64_t> head_{0};
  std::atomic<std::uint64_t> tail_{0};
};

TEST(BufferPool, OneAcquiringAndOneReleasingThreadNeverShareAnIndex) {
  constexpr std::uint32_t count = 8;
  constexpr std::uint64_t cycles = 1'000'000;
  BufferPool pool(count, sizeof(std::uint64_t) * 4);
  std::array<std::atomic<int>, count> owned{};  // 1 while some thread holds the index
  IndexQueue queue;
  std::atomic<std::uint64_t> double_handouts{0};
  std::atomic<std::uint64_t> corrupt{0};
  std::atomic<std::uint64_t> refused_releases{0};
  std::uint64_t empty_polls = 0;

  std::thread releaser([&] {
    std::uint64_t expect = 0;
    while (expect < cycles) {
      std::uint32_t index = 0;
      if (!queue.pop(index)) {
        std::this_thread::yield();
        continue;
      }
      std::uint64_t stamp[4];
      std::memcpy(stamp, pool.buffer(index).data(), sizeof(stamp));
      if (stamp[0] != expect || stamp[3] != ~expect) {
        corrupt.fetch_add(1U);
      }
      if (owned[index].exchange(0) != 1) {
        double_handouts.fetch_add(1U);
      }
      if (!pool.release(index)) {
        refused_releases.fetch_add(1U);
      }
      ++expect;
    }
  });

  for (std::uint64_t cycle = 0; cycle < cycles;) {
    const auto index = pool.try_acquire();
    if (!index) {
      ++empty_polls;
      std::this_thread::yield();
      continue;
    }
    if (owned[*index].exchange(1) != 0) {
      double_handouts.fetch_add(1U);
    }
    const std::uint64_t stamp[4] = {cycle, 0, 0, ~cycle};
    std::memcpy(pool.buffer(*index).data(), stamp, sizeof(stamp));
    while (!queue.push(*index)) {
      std::this_thread::yield();
    }
    ++cycle;
  }
  releaser.join();

  EXPECT_EQ(double_handouts.load(), 0U);
  EXPECT_EQ(corrupt.load(), 0U);
  EXPECT_EQ(refused_releases.load(), 0U);
  EXPECT_EQ(pool.available(), count);
  // The queue holds 16 > 8 indices, so the acquirer must have run the pool dry at times: the
  // exhaustion path was exercised under contention.
  EXPECT_GT(empty_polls, 0U);
  std::set<std::uint32_t> all;
  while (const auto index = pool.try_acquire()) {
    all.insert(*index);
  }
  EXPECT_EQ(all.size(), count) << "free list lost or duplicated an index";
}

TEST(BufferPool, TwoThreadsAcquiringAndReleasingNeverShareAnIndex) {
  constexpr std::uint32_t count = 3;
  constexpr int cycles_per_thread = 500'000;
  BufferPool pool(count, 64);
  std::array<std::atomic<int>, count> owned{};
  std::atomic<std::uint64_t> double_handouts{0};
  std::atomic<std::uint64_t> corrupt{0};

  auto worker = [&](std::uint8_t tag) {
    for (int done = 0; done < cycles_per_thread;) {
      const auto index = pool.try_acquire();
      if (!index) {
        std::this_thread::yield();
        continue;
      }
      if (owned[*index].exchange(1) != 0) {
        double_handouts.fetch_add(1U);
      }
      auto bytes = pool.buffer(*index);
      std::memset(bytes.data(), tag, bytes.size());
      for (std::uint8_t b : bytes) {
        if (b != tag) {
          corrupt.fetch_add(1U);
          break;
        }
      }
      owned[*index].store(0);
      if (!pool.release(*index)) {
        corrupt.fetch_add(1U);
      }
      ++done;
    }
  };
  std::thread a(worker, std::uint8_t{0x5A});
  std::thread b(worker, std::uint8_t{0xA5});
  a.join();
  b.join();
  EXPECT_EQ(double_handouts.load(), 0U);
  EXPECT_EQ(corrupt.load(), 0U);
  EXPECT_EQ(pool.available(), count);
}

}  // namespace
}  // namespace vio::rt
