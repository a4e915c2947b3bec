// FakeClock: manual time that sleeping moves forward, never backwards (except set_ns).
#include <gtest/gtest.h>

#include <stdexcept>
#include <thread>
#include <vector>

#include "vio/drivers/fake_clock.hpp"

namespace vio::drivers {
namespace {

TEST(FakeClock, StartsWhereToldAndAdvances) {
  FakeClock clock(1'000);
  const hal::Clock& c = clock;
  EXPECT_EQ(c.now_ns(), 1'000);
  clock.advance_ns(500);
  EXPECT_EQ(c.now_ns(), 1'500);
  clock.advance_ns(0);
  EXPECT_EQ(c.now_ns(), 1'500);
  EXPECT_THROW(clock.advance_ns(-1), std::invalid_argument);
  EXPECT_EQ(c.now_ns(), 1'500);
}

TEST(FakeClock, SleepJumpsForwardButNotBack) {
  FakeClock clock(100);
  hal::Clock& c = clock;
  c.sleep_until_ns(250);
  EXPECT_EQ(c.now_ns(), 250);
  c.sleep_until_ns(200);
  EXPECT_EQ(c.now_ns(), 250) << "a wake-up time in the past returns at once";
  EXPECT_EQ(clock.sleep_calls(), 2U);
}

TEST(FakeClock, SetCanGoBackwards) {
  FakeClock clock(100);
  clock.set_ns(-5);
  EXPECT_EQ(clock.now_ns(), -5);
}

TEST(FakeClock, ConcurrentSleepersLeaveTheLatestTime) {
  FakeClock clock;
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&clock, t] {
      for (std::int64_t i = 0; i < 10'000; ++i) {
        clock.sleep_until_ns(i * 4 + t);
      }
    });
  }
  for (auto& th : threads) {
    th.join();
  }
  EXPECT_EQ(clock.now_ns(), 9'999 * 4 + 3);
  EXPECT_EQ(clock.sleep_calls(), 40'000U);
}

}  // namespace
}  // namespace vio::drivers
