#include "vio/drivers/v4l2/grey_conversion.hpp"

#include <cstring>

namespace vio::drivers {

void convert_to_grey8(hal::PixelFormat from, const std::uint8_t* src, std::size_t src_stride,
                      std::uint32_t width, std::uint32_t height, std::uint8_t* dst,
                      std::size_t dst_stride) noexcept {
  for (std::uint32_t y = 0; y < height; ++y) {
    const std::uint8_t* s = src + y * src_stride;
    std::uint8_t* d = dst + y * dst_stride;
    switch (from) {
      case hal::PixelFormat::grey8:
        std::memcpy(d, s, width);
        break;
      case hal::PixelFormat::yuyv:
        for (std::uint32_t x = 0; x < width; ++x) {
          d[x] = s[2U * x];
        }
        break;
      case hal::PixelFormat::y10:
        for (std::uint32_t x = 0; x < width; ++x) {
          // Little-endian word; the top 6 bits are zero by the format's definition (masked anyway).
          const unsigned v = (unsigned{s[2U * x]} | (unsigned{s[2U * x + 1U]} << 8U)) & 0x3FFU;
          d[x] = static_cast<std::uint8_t>(v >> 2U);
        }
        break;
      case hal::PixelFormat::y16:
        for (std::uint32_t x = 0; x < width; ++x) {
          d[x] = s[2U * x + 1U];  // the high byte of the little-endian word
        }
        break;
    }
  }
}

}  // namespace vio::drivers
