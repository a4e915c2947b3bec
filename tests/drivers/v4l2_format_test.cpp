// Format negotiation rules of the V4L2 camera (vio/drivers/v4l2/v4l2_format.hpp): no device needed.
#include <gtest/gtest.h>
#include <linux/videodev2.h>

#include <array>
#include <string>

#include "vio/drivers/v4l2/v4l2_format.hpp"

namespace vio::drivers {
namespace {

DeviceFormat good(std::uint32_t fourcc = V4L2_PIX_FMT_GREY, std::uint32_t bpp = 1) {
  return {640, 480, fourcc, V4L2_FIELD_NONE, 640 * bpp, 640 * bpp * 480};
}

TEST(V4l2Format, FourccsRoundTrip) {
  for (hal::PixelFormat f : {hal::PixelFormat::grey8, hal::PixelFormat::y10, hal::PixelFormat::y16,
                             hal::PixelFormat::yuyv}) {
    const auto back = pixel_format_of(v4l2_fourcc_of(f));
    ASSERT_TRUE(back.has_value());
    EXPECT_EQ(*back, f);
  }
  EXPECT_EQ(v4l2_fourcc_of(hal::PixelFormat::yuyv), V4L2_PIX_FMT_YUYV);
  EXPECT_FALSE(pixel_format_of(V4L2_PIX_FMT_MJPEG).has_value());
  EXPECT_STREQ(fourcc_text(V4L2_PIX_FMT_Y10).data(), "Y10 ");
  EXPECT_STREQ(fourcc_text(0x01020304).data(), "????");
}

TEST(V4l2Format, AcceptsWhatWasAskedWithRowPadding) {
  std::array<char, 128> msg{};
  DeviceFormat f = good();
  EXPECT_TRUE(check_device_format({640, 480, hal::PixelFormat::grey8}, f, msg.data(), msg.size()));
  EXPECT_STREQ(msg.data(), "");
  f.bytesperline = 704;  // aligned rows
  f.sizeimage = 704 * 479 + 640;  // the last row needs no padding
  EXPECT_TRUE(check_device_format({640, 480, hal::PixelFormat::grey8}, f, msg.data(), msg.size()));
  EXPECT_TRUE(check_device_format({640, 480, hal::PixelFormat::yuyv}, good(V4L2_PIX_FMT_YUYV, 2), msg.data(),
                                  msg.size()));
}

TEST(V4l2Format, NamesWhatTheDeviceGaveInstead) {
  std::array<char, 128> msg{};
  DeviceFormat f = good(V4L2_PIX_FMT_YUYV, 2);
  f.width = 320;
  f.height = 240;
  EXPECT_FALSE(check_device_format({640, 480, hal::PixelFormat::grey8}, f, msg.data(), msg.size()));
  EXPECT_STREQ(msg.data(), "device gave YUYV 320x240, asked GREY 640x480");

  f = good();
  f.field = V4L2_FIELD_INTERLACED;
  EXPECT_FALSE(check_device_format({640, 480, hal::PixelFormat::grey8}, f, msg.data(), msg.size()));
  EXPECT_NE(std::string(msg.data()).find("interlaced"), std::string::npos) << msg.data();

  f = good();
  f.bytesperline = 600;
  EXPECT_FALSE(check_device_format({640, 480, hal::PixelFormat::grey8}, f, msg.data(), msg.size()));
  EXPECT_NE(std::string(msg.data()).find("bytesperline 600"), std::string::npos) << msg.data();

  f = good(V4L2_PIX_FMT_Y16, 2);
  f.sizeimage = 1000;
  EXPECT_FALSE(check_device_format({640, 480, hal::PixelFormat::y16}, f, msg.data(), msg.size()));
  EXPECT_NE(std::string(msg.data()).find("sizeimage 1000"), std::string::npos) << msg.data();
}

TEST(V4l2Format, MessageIsTruncatedNotOverrun) {
  std::array<char, 12> msg{};
  msg.fill('x');
  DeviceFormat f = good();
  f.width = 1;
  EXPECT_FALSE(check_device_format({640, 480, hal::PixelFormat::grey8}, f, msg.data(), 8));
  EXPECT_EQ(std::string(msg.data()).size(), 7U);
  EXPECT_EQ(msg[8], 'x');
}

TEST(V4l2Format, FrameIntervals) {
  EXPECT_DOUBLE_EQ(fps_of_interval(1, 30), 30.0);
  EXPECT_NEAR(fps_of_interval(1001, 60000), 59.94006, 1e-5);
  EXPECT_EQ(fps_of_interval(0, 30), 0.0);
  EXPECT_EQ(fps_of_interval(1, 0), 0.0);
  const FrameInterval i30 = interval_for_fps(30.0);
  EXPECT_EQ(i30.numerator, 1U);
  EXPECT_EQ(i30.denominator, 30U);
  const FrameInterval ntsc = interval_for_fps(29.97);
  EXPECT_NEAR(fps_of_interval(ntsc.numerator, ntsc.denominator), 29.97, 1e-9);
  EXPECT_TRUE(frame_rate_matches(60.0, 59.94, 0.01));
  EXPECT_FALSE(frame_rate_matches(30.0, 59.94, 0.01));
  EXPECT_FALSE(frame_rate_matches(30.0, 0.0, 0.5)) << "an unknown rate never matches";
}

}  // namespace
}  // namespace vio::drivers
