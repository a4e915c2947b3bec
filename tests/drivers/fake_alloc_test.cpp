// After start, the fakes' steady-state calls allocate nothing (checked with the counting global
// operator new of vio::rt_alloc_guard), so upper-layer real-time paths can be tested on them.
#include <gtest/gtest.h>

#include <array>

#include "vio/drivers/fake_camera.hpp"
#include "vio/drivers/fake_can_bus.hpp"
#include "vio/drivers/fake_clock.hpp"
#include "vio/drivers/fake_gpio_edges.hpp"
#include "vio/drivers/fake_gpio_output.hpp"
#include "vio/drivers/fake_imu.hpp"
#include "vio/rt/alloc_guard.hpp"

namespace vio::drivers {
namespace {

constexpr std::int64_t ms = 1'000'000;

TEST(FakeAllocations, ReplacementOperatorNewIsActive) {
  ASSERT_TRUE(rt::alloc_guard::replacement_active());
}

TEST(FakeAllocations, CameraAcquireReleaseAllocatesNothing) {
  FakeClock clock;
  FakeCameraConfig cfg;
  cfg.width = 64;
  cfg.height = 48;
  cfg.buffer_count = 4;
  cfg.period_ns = 10 * ms;
  FakeCamera cam(clock, cfg);
  ASSERT_EQ(cam.start(), hal::IoStatus::ok);
  hal::Frame f;
  ASSERT_EQ(cam.acquire(f, 100 * ms), hal::IoStatus::ok);  // warm-up
  cam.release(f.buffer_index);

  rt::AllocGuard guard;
  int ok = 0;
  for (int i = 0; i < 1000; ++i) {
    if (cam.acquire(f, 100 * ms) == hal::IoStatus::ok) {
      ++ok;
      cam.release(f.buffer_index);
    }
    if (i % 7 == 0) {
      clock.advance_ns(60 * ms);  // some frames dropped on the way: that path too
    }
  }
  cam.release(1234);  // bad release path
  EXPECT_EQ(guard.allocations(), 0U);
  EXPECT_EQ(ok, 1000);
  EXPECT_GT(cam.stats().dropped, 0U);
}

TEST(FakeAllocations, ImuReadAllocatesNothing) {
  FakeClock clock;
  FakeImu imu(clock, FakeImu::stationary(0, 5 * ms, 1'000'000));
  ASSERT_EQ(imu.start(), hal::IoStatus::ok);
  std::array<hal::ImuSample, 32> buf{};
  std::size_t n = 0;
  ASSERT_EQ(imu.read(buf, n, 10 * ms), hal::IoStatus::ok);

  rt::AllocGuard guard;
  std::size_t total = 0;
  for (int i = 0; i < 1000; ++i) {
    if (i % 10 == 0) {
      imu.drop_next(1);
      clock.advance_ns(50 * ms);
    }
    if (imu.read(buf, n, 20 * ms) == hal::IoStatus::ok) {
      total += n;
    }
  }
  EXPECT_EQ(guard.allocations(), 0U);
  EXPECT_GT(total, 1000U);
}

TEST(FakeAllocations, CanAndGpioCallsAllocateNothing) {
  FakeClock clock;
  FakeCanBus bus(clock, 8, 8);
  FakeGpioEdges edges(clock, 8);
  FakeGpioOutput out(clock, 8, FakeGpioLoopback{&edges, 1, 0});

  rt::AllocGuard guard;
  hal::CanFrame f;
  f.id = 0x42;
  f.len = 8;
  hal::CanFrame got;
  hal::GpioEdge e;
  for (int i = 0; i < 1000; ++i) {
    EXPECT_EQ(bus.send(f), hal::IoStatus::ok);
    EXPECT_TRUE(bus.pop_sent(got));
    f.t_ns = clock.now_ns() + 1 * ms;
    EXPECT_TRUE(bus.script_receive(f));
    EXPECT_EQ(bus.receive(got, 2 * ms), hal::IoStatus::ok);
    EXPECT_EQ(out.set(i % 2 == 0, nullptr), hal::IoStatus::ok);
    FakeGpioWrite w;
    EXPECT_TRUE(out.pop_write(w));
    EXPECT_EQ(edges.wait(e, 1 * ms), hal::IoStatus::ok);
  }
  EXPECT_EQ(guard.allocations(), 0U);
}

}  // namespace
}  // namespace vio::drivers
