#pragma once
// FrozenFrameDetector: tells a frame that repeats the previous image (a stuck driver or sensor that
// keeps delivering the same buffer with new timestamps) from a real one. A real sensor's images
// differ between frames by at least their read noise, so exact equality of a grid of samples is the
// test: cheap (kSamplesX * kSamplesY reads per frame), no false alarm on a real camera, and a
// frozen stream would otherwise be tracked as "nothing moves" while the IMU says otherwise.
// Saturated or black frames also compare equal; they carry no features either, which is the same
// conclusion for the estimator (no visual information in this frame).
#include <array>
#include <cstddef>
#include <cstdint>

namespace vio::core {

class FrozenFrameDetector {
 public:
  static constexpr int kSamplesX = 32;
  static constexpr int kSamplesY = 24;

  // 8-bit image with the given row stride. Returns true when every sample equals the previous
  // frame's (false for the first frame and after a size change).
  bool is_repeat(const std::uint8_t* data, int width, int height, std::size_t stride_bytes);
  void reset() { have_previous_ = false; }

 private:
  std::array<std::uint8_t, kSamplesX * kSamplesY> samples_{};
  int width_ = 0, height_ = 0;
  bool have_previous_ = false;
};

}  // namespace vio::core
