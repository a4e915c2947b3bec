#pragma once
// Pixel-format negotiation rules for V4l2Camera: the fourcc of each hal::PixelFormat, and the check
// of what VIDIOC_S_FMT / VIDIOC_G_FMT and VIDIOC_S_PARM gave back against what was asked. A V4L2
// driver may adjust any field of the format it is given (V4L2 spec, "VIDIOC_G_FMT, VIDIOC_S_FMT,
// VIDIOC_TRY_FMT": "drivers should not return an error code unless the type field is invalid");
// the camera must notice, because the estimator's calibration holds for one size only.
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>

#include "vio/hal/camera.hpp"

namespace vio::drivers {

// V4L2_PIX_FMT_GREY, _Y10, _Y16, _YUYV.
[[nodiscard]] std::uint32_t v4l2_fourcc_of(hal::PixelFormat f) noexcept;
// The hal format of a fourcc, nullopt for anything else.
[[nodiscard]] std::optional<hal::PixelFormat> pixel_format_of(std::uint32_t fourcc) noexcept;
// The four characters, non-printable ones as '?', e.g. "YUYV", "Y10 ".
[[nodiscard]] std::array<char, 5> fourcc_text(std::uint32_t fourcc) noexcept;
[[nodiscard]] const char* pixel_format_name(hal::PixelFormat f) noexcept;  // "GREY", "Y10", ...

struct FormatRequest {
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  hal::PixelFormat format = hal::PixelFormat::grey8;
};

// The fields of struct v4l2_pix_format the camera relies on (as the device returned them).
struct DeviceFormat {
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  std::uint32_t fourcc = 0;
  std::uint32_t field = 0;          // enum v4l2_field; only V4L2_FIELD_NONE (progressive) is usable
  std::uint32_t bytesperline = 0;
  std::uint32_t sizeimage = 0;
};

// Compares what the device gave with what was asked. Returns true when usable; otherwise false
// with a message in msg (truncated to msg_size, always terminated; no allocation), e.g.
// "device gave YUYV 320x240, asked GREY 640x480" or "device gave interlaced field 4 (need
// progressive, V4L2_FIELD_NONE)" or "bytesperline 600 < width 640 * 1 byte".
bool check_device_format(const FormatRequest& asked, const DeviceFormat& got, char* msg,
                         std::size_t msg_size) noexcept;

// The frame rate of a V4L2 time-per-frame fraction (numerator/denominator seconds), 0 when the
// fraction is invalid (zero numerator or denominator).
[[nodiscard]] double fps_of_interval(std::uint32_t numerator, std::uint32_t denominator) noexcept;
// The fraction to ask for fps frames per second (1000/round(1000*fps): exact for integer and
// NTSC-style rates such as 29.97 = 30000/1001 within 1e-6 relative).
struct FrameInterval {
  std::uint32_t numerator = 1;
  std::uint32_t denominator = 30;
};
[[nodiscard]] FrameInterval interval_for_fps(double fps) noexcept;
// True when the device's rate is within relative tolerance of the asked one.
[[nodiscard]] bool frame_rate_matches(double asked_fps, double got_fps, double tolerance) noexcept;

}  // namespace vio::drivers
