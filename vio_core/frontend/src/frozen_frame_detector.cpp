#include "vio/core/frontend/frozen_frame_detector.hpp"

namespace vio::core {

bool FrozenFrameDetector::is_repeat(const std::uint8_t* data, int width, int height, std::size_t stride_bytes) {
  if (data == nullptr || width <= 0 || height <= 0) return false;
  const bool comparable = have_previous_ && width == width_ && height == height_;
  bool same = comparable;
  for (int j = 0; j < kSamplesY; ++j) {
    // Sample centres of a kSamplesX x kSamplesY grid (odd multiples of half a cell).
    const auto y = static_cast<std::size_t>((2 * j + 1) * height / (2 * kSamplesY));
    for (int i = 0; i < kSamplesX; ++i) {
      const auto x = static_cast<std::size_t>((2 * i + 1) * width / (2 * kSamplesX));
      const std::uint8_t v = data[y * stride_bytes + x];
      std::uint8_t& s = samples_[static_cast<std::size_t>(j * kSamplesX + i)];
      same = same && v == s;
      s = v;
    }
  }
  width_ = width;
  height_ = height;
  have_previous_ = true;
  return same;
}

}  // namespace vio::core
