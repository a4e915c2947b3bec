#pragma once
// Conversion of the luma formats a V4L2 camera may deliver to the 8-bit grey the estimator uses,
// into a caller-provided (preallocated) buffer: one copy per frame, the only one in the capture
// path (GREY frames are handed on in place, zero-copy).
//  - YUYV (V4L2_PIX_FMT_YUYV, 4:2:2 packed Y0 U0 Y1 V0): the Y bytes, every other byte;
//  - Y10 (V4L2_PIX_FMT_Y10, 10 bits in the low bits of a little-endian 16-bit word): value >> 2;
//  - Y16 (V4L2_PIX_FMT_Y16, little-endian 16 bits): value >> 8, the high byte.
// Truncating shifts keep the mapping monotonic and cost nothing; the lost low bits are below the
// sensor noise of the cameras VIO uses (EuRoC's MT9V034 has ~4-5 DN of read noise at 10 bits).
#include <cstddef>
#include <cstdint>

#include "vio/hal/camera.hpp"

namespace vio::drivers {

// True when frames of format f must be converted to be grey8 (everything but grey8).
[[nodiscard]] constexpr bool needs_grey_conversion(hal::PixelFormat f) noexcept {
  return f != hal::PixelFormat::grey8;
}

// Converts width x height pixels of format `from` (rows src_stride bytes apart) into 8-bit grey
// (rows dst_stride >= width bytes apart). src must hold src_stride * (height - 1) + width *
// bytes_per_pixel(from) bytes. grey8 is copied row by row.
void convert_to_grey8(hal::PixelFormat from, const std::uint8_t* src, std::size_t src_stride,
                      std::uint32_t width, std::uint32_t height, std::uint8_t* dst,
                      std::size_t dst_stride) noexcept;

}  // namespace vio::drivers
