// YUYV / Y10 / Y16 to grey8 (grey_conversion.hpp) and the errno, back-off and device-name rules of
// the V4L2 camera (v4l2_error.hpp, reopen_backoff.hpp, device_path.hpp).
#include <gtest/gtest.h>

#include <cerrno>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include "vio/drivers/v4l2/device_path.hpp"
#include "vio/drivers/v4l2/grey_conversion.hpp"
#include "vio/drivers/v4l2/reopen_backoff.hpp"
#include "vio/drivers/v4l2/v4l2_error.hpp"

namespace vio::drivers {
namespace {

TEST(V4l2GreyConversion, YuyvKeepsTheLumaBytesAndSkipsRowPadding) {
  const std::uint32_t w = 4, h = 2;
  const std::size_t stride = 2 * w + 4;  // 4 padding bytes per row
  std::vector<std::uint8_t> src(stride * h, 0xEE);
  for (std::uint32_t y = 0; y < h; ++y) {
    for (std::uint32_t x = 0; x < w; ++x) {
      src[y * stride + 2 * x] = static_cast<std::uint8_t>(10 * y + x);  // Y
      src[y * stride + 2 * x + 1] = 0x80;                                // U or V
    }
  }
  std::vector<std::uint8_t> dst(w * h, 0);
  convert_to_grey8(hal::PixelFormat::yuyv, src.data(), stride, w, h, dst.data(), w);
  EXPECT_EQ(dst, (std::vector<std::uint8_t>{0, 1, 2, 3, 10, 11, 12, 13}));
}

TEST(V4l2GreyConversion, Y10ShiftsTwoBitsAndMasksTheUnusedOnes) {
  // 0x3FF -> 255, 0x200 -> 128, 0x003 -> 0, 0xFC04 (junk in the top 6 bits) -> 0x004 >> 2 = 1.
  const std::vector<std::uint8_t> src{0xFF, 0x03, 0x00, 0x02, 0x03, 0x00, 0x04, 0xFC};
  std::vector<std::uint8_t> dst(4, 0);
  convert_to_grey8(hal::PixelFormat::y10, src.data(), src.size(), 4, 1, dst.data(), 4);
  EXPECT_EQ(dst, (std::vector<std::uint8_t>{255, 128, 0, 1}));
}

TEST(V4l2GreyConversion, Y16TakesTheHighByte) {
  const std::vector<std::uint8_t> src{0xFF, 0x12, 0x00, 0xFF, 0x7F, 0x00};
  std::vector<std::uint8_t> dst(3, 0);
  convert_to_grey8(hal::PixelFormat::y16, src.data(), src.size(), 3, 1, dst.data(), 3);
  EXPECT_EQ(dst, (std::vector<std::uint8_t>{0x12, 0xFF, 0x00}));
}

TEST(V4l2GreyConversion, GreyIsCopiedRowByRowIntoAPaddedTarget) {
  const std::vector<std::uint8_t> src{1, 2, 9, 3, 4, 9};  // stride 3, width 2
  std::vector<std::uint8_t> dst(8, 0xAA);                 // stride 4
  convert_to_grey8(hal::PixelFormat::grey8, src.data(), 3, 2, 2, dst.data(), 4);
  EXPECT_EQ(dst, (std::vector<std::uint8_t>{1, 2, 0xAA, 0xAA, 3, 4, 0xAA, 0xAA}));
  EXPECT_FALSE(needs_grey_conversion(hal::PixelFormat::grey8));
  EXPECT_TRUE(needs_grey_conversion(hal::PixelFormat::yuyv));
}

TEST(V4l2Errno, StreamErrorsMapToActions) {
  EXPECT_EQ(classify_stream_errno(EAGAIN).action, V4l2ErrorAction::wait);
  EXPECT_EQ(classify_stream_errno(EINTR).action, V4l2ErrorAction::retry);
  for (int e : {ENODEV, ENXIO}) {
    EXPECT_EQ(classify_stream_errno(e).action, V4l2ErrorAction::reopen);
    EXPECT_EQ(classify_stream_errno(e).status, hal::IoStatus::no_device);
  }
  for (int e : {EIO, EPIPE, EINVAL, ENOMEM}) {
    EXPECT_EQ(classify_stream_errno(e).action, V4l2ErrorAction::reopen) << errno_name(e);
    EXPECT_EQ(classify_stream_errno(e).status, hal::IoStatus::io_error) << errno_name(e);
  }
  EXPECT_EQ(status_of_setup_errno(ENOENT), hal::IoStatus::no_device);
  EXPECT_EQ(status_of_setup_errno(EBUSY), hal::IoStatus::io_error);
  EXPECT_STREQ(errno_name(ENODEV), "ENODEV");
  EXPECT_STREQ(errno_name(100000), "unknown errno");
}

TEST(V4l2ReopenBackoff, DoublesUpToTheBoundAndGivesUp) {
  ReopenBackoff b(10, 45, 5);
  b.lost(1000);
  EXPECT_FALSE(b.due(1009));
  EXPECT_TRUE(b.due(1010));
  b.failed(1010);
  EXPECT_EQ(b.next_attempt_ns(), 1030);
  b.failed(1030);
  EXPECT_EQ(b.next_attempt_ns(), 1070);
  b.failed(1070);
  EXPECT_EQ(b.current_wait_ns(), 45) << "bounded";
  b.failed(1115);
  EXPECT_EQ(b.current_wait_ns(), 45);
  EXPECT_FALSE(b.exhausted());
  b.failed(1160);
  EXPECT_TRUE(b.exhausted());
  EXPECT_FALSE(b.due(1'000'000)) << "no more attempts after max_attempts failures";
  b.reset();
  EXPECT_FALSE(b.exhausted());
  EXPECT_EQ(b.current_wait_ns(), 10);
}

TEST(V4l2ReopenBackoff, UnlimitedAttempts) {
  ReopenBackoff b(1, 8, 0);
  b.lost(0);
  for (int i = 0; i < 100; ++i) {
    b.failed(i);
  }
  EXPECT_FALSE(b.exhausted());
  EXPECT_EQ(b.current_wait_ns(), 8);
}

TEST(V4l2DevicePath, PathsVideoNAndByIdNames) {
  EXPECT_EQ(resolve_v4l2_device_path("/dev/video2"), "/dev/video2");
  EXPECT_EQ(resolve_v4l2_device_path("./cam"), "./cam");
  EXPECT_EQ(resolve_v4l2_device_path("video0"), "/dev/video0");
  EXPECT_EQ(resolve_v4l2_device_path("usb-Arducam_OV9281-video-index0"),
            "/dev/v4l/by-id/usb-Arducam_OV9281-video-index0");
  EXPECT_EQ(resolve_v4l2_device_path("video"), "/dev/v4l/by-id/video");
  EXPECT_EQ(resolve_v4l2_device_path("videoX1"), "/dev/v4l/by-id/videoX1");
  EXPECT_THROW((void)resolve_v4l2_device_path(""), std::invalid_argument);
  EXPECT_THROW((void)resolve_v4l2_device_path(".."), std::invalid_argument);
}

}  // namespace
}  // namespace vio::drivers
