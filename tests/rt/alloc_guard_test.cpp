#include "vio/rt/alloc_guard.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <memory>
#include <new>
#include <thread>
#include <vector>

#include "rt_test_support.hpp"
#include "vio/rt/clock.hpp"
#include "vio/rt/latency_histogram.hpp"
#include "vio/rt/latest_value.hpp"
#include "vio/rt/rt_thread.hpp"
#include "vio/rt/spsc_ring.hpp"

namespace {

using vio::rt::AllocGuard;
using vio::rt::alloc_guard::ScopedRtSection;
using vio::rt::test::escape;

TEST(AllocGuard, ReplacementIsActive) { EXPECT_TRUE(vio::rt::alloc_guard::replacement_active()); }

TEST(AllocGuard, CountsVectorGrowth) {
  std::size_t allocs = 0;
  std::size_t frees = 0;
  {
    AllocGuard guard;
    std::vector<int> v;
    for (int i = 0; i < 100; ++i) {
      v.push_back(i);
      escape(v.data());
    }
    allocs = guard.allocations();
    frees = guard.deallocations();
  }
  EXPECT_GE(allocs, 1U);
  EXPECT_EQ(frees + 1, allocs);  // every growth frees the previous buffer; the last one is still alive
}

struct alignas(128) OverAligned {
  unsigned char bytes[128];
};

TEST(AllocGuard, CountsEveryOperatorNewForm) {
  AllocGuard guard;
  auto* a = new int(1);
  escape(a);
  auto* b = new int[4];
  escape(b);
  auto* c = new OverAligned;
  escape(c);
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(c) % 128, 0U);
  auto* d = new (std::nothrow) int(2);
  escape(d);
  auto* e = new (std::nothrow) OverAligned[2];
  escape(e);
  EXPECT_EQ(guard.allocations(), 5U);
  delete a;
  delete[] b;
  delete c;
  delete d;
  delete[] e;
  EXPECT_EQ(guard.deallocations(), 5U);
  delete static_cast<int*>(nullptr);  // deleting null is not a deallocation
  EXPECT_EQ(guard.deallocations(), 5U);
}

TEST(AllocGuard, UnarmedAllocationsAreNotCounted) {
  std::size_t before = 0;
  {
    AllocGuard guard;
    before = guard.allocations();
  }
  auto p = std::make_unique<int>(3);  // outside any guard
  escape(p.get());
  AllocGuard guard;
  EXPECT_EQ(before, 0U);
  EXPECT_EQ(guard.allocations(), 0U);
}

TEST(AllocGuard, NestedGuardsEachCountTheirOwnScope) {
  AllocGuard outer;
  auto a = std::make_unique<int>(1);
  escape(a.get());
  {
    AllocGuard inner;
    auto b = std::make_unique<int>(2);
    escape(b.get());
    EXPECT_EQ(inner.allocations(), 1U);
  }
  EXPECT_EQ(outer.allocations(), 2U);
}

// The real-time primitives themselves must not touch the heap once constructed.
TEST(AllocGuard, RtPrimitivesDoNotAllocate) {
  auto ring = std::make_unique<vio::rt::SpscRing<std::uint64_t, 64>>();
  auto hist = std::make_unique<vio::rt::LatencyHistogram>();
  vio::rt::LatestValue<std::uint64_t> lv;
  AllocGuard guard;
  for (std::uint64_t i = 0; i < 10'000; ++i) {
    ASSERT_TRUE(ring->try_push(i));
    ASSERT_TRUE(ring->try_emplace(i + 1));
    std::uint64_t v = 0;
    ASSERT_TRUE(ring->try_pop(v));
    ASSERT_NE(ring->front(), nullptr);
    ring->pop();
    lv.publish(i);
    ASSERT_EQ(lv.read(), i);
    hist->record(vio::rt::monotonic_now_ns() & 0xFFFFF);
  }
  (void)hist->summary();
  (void)vio::rt::thread_cpu_time_ns();
  EXPECT_EQ(guard.allocations(), 0U);
  EXPECT_EQ(guard.deallocations(), 0U);
}

// Another thread allocating flat out must not show up in this thread's guard, and its own guard
// counts exactly its own allocations.
TEST(AllocGuard, CountsArePerThread) {
  std::atomic<bool> stop{false};
  std::atomic<bool> started{false};
  std::size_t other_counted = 0;
  std::uint64_t other_made = 0;
  std::thread noisy([&] {
    AllocGuard g;
    started.store(true);
    while (!stop.load(std::memory_order_relaxed)) {
      auto p = std::make_unique<std::uint64_t>(other_made);
      escape(p.get());
      ++other_made;
    }
    other_counted = g.allocations();
  });
  while (!started.load()) std::this_thread::yield();

  auto ring = std::make_unique<vio::rt::SpscRing<int, 16>>();
  std::size_t mine = 1;
  {
    AllocGuard guard;
    for (int i = 0; i < 200'000; ++i) {
      ring->try_push(i);
      int v = 0;
      ring->try_pop(v);
    }
    mine = guard.allocations();
  }
  stop.store(true);
  noisy.join();
  EXPECT_EQ(mine, 0U);
  EXPECT_GT(other_made, 0U);
  EXPECT_EQ(other_counted, other_made);
}

// A real-time thread body marks itself; the test reads the process-wide total after join().
TEST(ScopedRtSection, ProcessWideTotalAfterJoin) {
  vio::rt::alloc_guard::reset_rt_section_counters();
  auto ring = std::make_unique<vio::rt::SpscRing<int, 1024>>();
  std::size_t clean_local = 99;
  std::size_t dirty_local = 0;
  {
    vio::rt::RtThread clean({.name = "clean"}, [&] {
      ScopedRtSection section;
      for (int i = 0; i < 1000; ++i) ring->try_push(i);
      clean_local = section.allocations();
    });
    clean.join();
  }
  EXPECT_EQ(clean_local, 0U);
  EXPECT_EQ(vio::rt::alloc_guard::rt_section_allocations(), 0U);

  {
    vio::rt::RtThread dirty({.name = "dirty"}, [&] {
      ScopedRtSection section;
      for (int i = 0; i < 3; ++i) {
        auto p = std::make_unique<int>(i);
        escape(p.get());
      }
      dirty_local = section.allocations();
    });
    // Allocations on this (non-section) thread meanwhile do not count.
    for (int i = 0; i < 100; ++i) {
      auto p = std::make_unique<int>(i);
      escape(p.get());
    }
    dirty.join();
  }
  EXPECT_EQ(dirty_local, 3U);
  EXPECT_EQ(vio::rt::alloc_guard::rt_section_allocations(), 3U);
  EXPECT_EQ(vio::rt::alloc_guard::rt_section_deallocations(), 3U);

  // A plain AllocGuard does not feed the process-wide total.
  {
    AllocGuard g;
    auto p = std::make_unique<int>(1);
    escape(p.get());
  }
  EXPECT_EQ(vio::rt::alloc_guard::rt_section_allocations(), 3U);
}

}  // namespace
