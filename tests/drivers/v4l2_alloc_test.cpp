// V4l2Camera allocates nothing in acquire()/release(), also through device loss, failed reopens,
// a reopen and conversion, on a scripted device (v4l2_fake_device.hpp).
#include <gtest/gtest.h>

#include <memory>

#include "v4l2_fake_device.hpp"
#include "vio/drivers/v4l2/v4l2_camera.hpp"
#include "vio/rt/alloc_guard.hpp"

namespace vio::drivers {
namespace {

constexpr std::int64_t ms = 1'000'000;

TEST(V4l2Allocations, ReplacementOperatorNewIsActive) { ASSERT_TRUE(rt::alloc_guard::replacement_active()); }

TEST(V4l2Allocations, CaptureReopenAndConversionAllocateNothing) {
  for (hal::PixelFormat fmt : {hal::PixelFormat::grey8, hal::PixelFormat::yuyv}) {
    auto dev = std::make_unique<test::FakeV4l2Device>(64 * 48 * 2);
    V4l2CameraConfig c;
    c.device = "/dev/video0";
    c.width = 64;
    c.height = 48;
    c.format = fmt;
    c.reopen_backoff_min_ns = 5 * ms;
    c.reopen_backoff_max_ns = 20 * ms;
    V4l2Camera cam(c, *dev);
    ASSERT_EQ(cam.start(), hal::IoStatus::ok) << cam.last_error();
    dev->period_ns = 10 * ms;
    dev->next_frame_ns = dev->mono_ns + dev->period_ns;
    std::size_t ok = 0;
    rt::AllocGuard guard;
    for (int i = 0; i < 300; ++i) {
      if (i == 100) dev->unplug();
      if (i == 110) dev->replug();
      if (i == 200) dev->dqbuf_error = EIO;
      hal::Frame f;
      if (cam.acquire(f, 30 * ms) == hal::IoStatus::ok) {
        ++ok;
        cam.release(f.buffer_index);
      }
    }
    (void)cam.stats();
    EXPECT_EQ(guard.allocations(), 0U) << pixel_format_name(fmt);
    EXPECT_GT(ok, 250U);
    EXPECT_EQ(cam.stats().reopens, 2U);
  }
}

}  // namespace
}  // namespace vio::drivers
