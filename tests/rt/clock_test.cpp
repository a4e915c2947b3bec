#include "vio/rt/clock.hpp"

#include <gtest/gtest.h>
#include <pthread.h>
#include <signal.h>

#include <atomic>
#include <cstdint>
#include <thread>

namespace {

using namespace vio::rt;

TEST(Clock, Constants) {
  EXPECT_EQ(kNsPerUs, 1000);
  EXPECT_EQ(kNsPerMs, 1000 * kNsPerUs);
  EXPECT_EQ(kNsPerS, 1000 * kNsPerMs);
}

TEST(Clock, Conversions) {
  EXPECT_EQ(ns_from_s(1.0), kNsPerS);
  EXPECT_EQ(ns_from_s(0.0000000015), 2);  // rounds to nearest
  EXPECT_EQ(ns_from_s(-0.25), -250'000'000);
  EXPECT_EQ(ns_from_s(1e9), 1'000'000'000LL * kNsPerS);  // 31.7 years fits easily
  EXPECT_DOUBLE_EQ(s_from_ns(1'500'000'000), 1.5);
  EXPECT_EQ(ns_from_us(3), 3000);
  EXPECT_EQ(ns_from_ms(3), 3'000'000);
  EXPECT_DOUBLE_EQ(us_from_ns(2500), 2.5);
  EXPECT_DOUBLE_EQ(ms_from_ns(2'500'000), 2.5);
  for (std::int64_t t : {0LL, 1LL, 999'999'999LL, 1'000'000'000LL, 123'456'789'012LL}) {
    EXPECT_EQ(ns_from_timespec(timespec_from_ns(t)), t);
  }
  const timespec neg = timespec_from_ns(-1);
  EXPECT_EQ(neg.tv_sec, -1);
  EXPECT_EQ(neg.tv_nsec, 999'999'999);
  EXPECT_EQ(ns_from_timespec(neg), -1);
}

TEST(Clock, MonotonicNeverGoesBackwards) {
  std::int64_t last = monotonic_now_ns();
  EXPECT_GT(last, 0);
  for (int i = 0; i < 100'000; ++i) {
    const std::int64_t now = monotonic_now_ns();
    ASSERT_GE(now, last);
    last = now;
  }
}

TEST(Clock, SleepUntilReachesTheDeadline) {
  const std::int64_t start = monotonic_now_ns();
  const std::int64_t deadline = start + 3 * kNsPerMs;
  EXPECT_EQ(sleep_until_ns(deadline), 0);
  const std::int64_t end = monotonic_now_ns();
  EXPECT_GE(end, deadline);
  EXPECT_LT(end - start, 2 * kNsPerS);  // generous: loaded CI machines
}

TEST(Clock, SleepUntilPastDeadlineReturnsAtOnce) {
  const std::int64_t start = monotonic_now_ns();
  EXPECT_EQ(sleep_until_ns(start - kNsPerS), 0);
  EXPECT_LT(monotonic_now_ns() - start, 100 * kNsPerMs);
}

TEST(Clock, SleepForIsRelative) {
  const std::int64_t start = monotonic_now_ns();
  EXPECT_EQ(sleep_for_ns(2 * kNsPerMs), 0);
  EXPECT_GE(monotonic_now_ns() - start, 2 * kNsPerMs);
}

std::atomic<int> g_signals{0};
void on_signal(int) { g_signals.fetch_add(1, std::memory_order_relaxed); }

// Signals interrupt clock_nanosleep with EINTR (the handler is installed without SA_RESTART);
// sleep_until_ns must resume and still wake at the deadline, not early.
TEST(Clock, SleepUntilSurvivesSignals) {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;
  struct sigaction old {};
  ASSERT_EQ(sigaction(SIGUSR1, &sa, &old), 0);

  std::atomic<bool> sleeping{false};
  std::atomic<bool> finished{false};
  std::int64_t deadline = 0;
  std::int64_t woke = 0;
  int rc = -1;
  std::thread sleeper([&] {
    deadline = monotonic_now_ns() + 200 * kNsPerMs;
    sleeping.store(true);
    rc = sleep_until_ns(deadline);
    woke = monotonic_now_ns();
    finished.store(true);
  });
  while (!sleeping.load()) std::this_thread::yield();
  for (int i = 0; i < 5 && !finished.load(); ++i) {
    sleep_for_ns(10 * kNsPerMs);
    pthread_kill(sleeper.native_handle(), SIGUSR1);
  }
  sleeper.join();
  sigaction(SIGUSR1, &old, nullptr);

  EXPECT_EQ(rc, 0);
  EXPECT_GE(woke, deadline);
  EXPECT_GT(g_signals.load(), 0);
}

TEST(Clock, ThreadCpuTimeAdvancesWithWork) {
  const std::int64_t t0 = thread_cpu_time_ns();
  volatile std::uint64_t x = 0;
  const std::int64_t wall0 = monotonic_now_ns();
  while (monotonic_now_ns() - wall0 < 20 * kNsPerMs) x = x + 1;
  const std::int64_t t1 = thread_cpu_time_ns();
  EXPECT_GT(t1, t0);
  // Sleeping burns (almost) no CPU time.
  const std::int64_t s0 = thread_cpu_time_ns();
  sleep_for_ns(20 * kNsPerMs);
  EXPECT_LT(thread_cpu_time_ns() - s0, 10 * kNsPerMs);
}

}  // namespace
