#include "vio/drivers/v4l2/v4l2_format.hpp"

#include <linux/videodev2.h>

#include <cmath>
#include <cstdio>

namespace vio::drivers {

std::uint32_t v4l2_fourcc_of(hal::PixelFormat f) noexcept {
  switch (f) {
    case hal::PixelFormat::grey8: return V4L2_PIX_FMT_GREY;
    case hal::PixelFormat::y10: return V4L2_PIX_FMT_Y10;
    case hal::PixelFormat::y16: return V4L2_PIX_FMT_Y16;
    case hal::PixelFormat::yuyv: return V4L2_PIX_FMT_YUYV;
  }
  return 0;
}

std::optional<hal::PixelFormat> pixel_format_of(std::uint32_t fourcc) noexcept {
  switch (fourcc) {
    case V4L2_PIX_FMT_GREY: return hal::PixelFormat::grey8;
    case V4L2_PIX_FMT_Y10: return hal::PixelFormat::y10;
    case V4L2_PIX_FMT_Y16: return hal::PixelFormat::y16;
    case V4L2_PIX_FMT_YUYV: return hal::PixelFormat::yuyv;
    default: return std::nullopt;
  }
}

std::array<char, 5> fourcc_text(std::uint32_t fourcc) noexcept {
  std::array<char, 5> s{};
  for (std::size_t i = 0; i < 4; ++i) {
    const auto c = static_cast<unsigned char>((fourcc >> (8U * i)) & 0xFFU);
    s[i] = (c >= 0x20 && c < 0x7F) ? static_cast<char>(c) : '?';
  }
  s[4] = '\0';
  return s;
}

const char* pixel_format_name(hal::PixelFormat f) noexcept {
  switch (f) {
    case hal::PixelFormat::grey8: return "GREY";
    case hal::PixelFormat::y10: return "Y10";
    case hal::PixelFormat::y16: return "Y16";
    case hal::PixelFormat::yuyv: return "YUYV";
  }
  return "?";
}

bool check_device_format(const FormatRequest& asked, const DeviceFormat& got, char* msg,
                         std::size_t msg_size) noexcept {
  const std::uint32_t want_fourcc = v4l2_fourcc_of(asked.format);
  if (got.fourcc != want_fourcc || got.width != asked.width || got.height != asked.height) {
    std::snprintf(msg, msg_size, "device gave %s %ux%u, asked %s %ux%u", fourcc_text(got.fourcc).data(),
                  got.width, got.height, fourcc_text(want_fourcc).data(), asked.width, asked.height);
    return false;
  }
  if (got.field != V4L2_FIELD_NONE) {
    std::snprintf(msg, msg_size,
                  "device gave interlaced field %u (need progressive frames, V4L2_FIELD_NONE)", got.field);
    return false;
  }
  const std::uint64_t row_bytes = std::uint64_t{got.width} * hal::bytes_per_pixel(asked.format);
  if (got.bytesperline < row_bytes) {
    std::snprintf(msg, msg_size, "device gave bytesperline %u < width %u * %u bytes", got.bytesperline,
                  got.width, hal::bytes_per_pixel(asked.format));
    return false;
  }
  // The last row needs only its pixels, not the padding after them.
  const std::uint64_t need = got.height == 0 ? 0
                                             : std::uint64_t{got.bytesperline} * (got.height - 1U) + row_bytes;
  if (got.sizeimage < need) {
    std::snprintf(msg, msg_size, "device gave sizeimage %u < %llu bytes of %u rows of %u", got.sizeimage,
                  static_cast<unsigned long long>(need), got.height, got.bytesperline);
    return false;
  }
  if (msg_size > 0) {
    msg[0] = '\0';
  }
  return true;
}

double fps_of_interval(std::uint32_t numerator, std::uint32_t denominator) noexcept {
  if (numerator == 0 || denominator == 0) {
    return 0.0;
  }
  return static_cast<double>(denominator) / static_cast<double>(numerator);
}

FrameInterval interval_for_fps(double fps) noexcept {
  FrameInterval f;
  if (!(fps > 0.0) || !std::isfinite(fps)) {
    return f;
  }
  // 1000 / (1000 fps) keeps 29.97 and 59.94 exact enough; whole rates come out as 1/fps.
  const double milli = std::round(fps * 1000.0);
  if (milli < 1.0 || milli > 4.0e9) {
    return f;
  }
  f.numerator = 1000;
  f.denominator = static_cast<std::uint32_t>(milli);
  if (f.denominator % 1000U == 0U) {
    f.numerator = 1;
    f.denominator /= 1000U;
  }
  return f;
}

bool frame_rate_matches(double asked_fps, double got_fps, double tolerance) noexcept {
  if (!(asked_fps > 0.0) || !(got_fps > 0.0)) {
    return false;
  }
  return std::fabs(got_fps - asked_fps) <= tolerance * asked_fps;
}

}  // namespace vio::drivers
