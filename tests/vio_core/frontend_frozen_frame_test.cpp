// FrozenFrameDetector: repeats of the previous image are recognised, real (noisy) frames are not.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

#include "vio/core/frontend/frozen_frame_detector.hpp"

namespace vio::core {
namespace {

std::vector<std::uint8_t> noisy_image(int w, int h, std::size_t stride, std::mt19937& rng) {
  std::vector<std::uint8_t> img(stride * static_cast<std::size_t>(h), 0);
  std::normal_distribution<double> noise(0.0, 1.0);  // one DN of read noise on a gradient
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const double v = 60.0 + 0.2 * x + 0.1 * y + noise(rng);
      img[static_cast<std::size_t>(y) * stride + static_cast<std::size_t>(x)] = static_cast<std::uint8_t>(std::clamp(v, 0.0, 255.0));
    }
  }
  return img;
}

TEST(FrozenFrameDetector, RepeatedImageIsRecognisedNoisyFramesAreNot) {
  std::mt19937 rng(1);
  FrozenFrameDetector d;
  const int w = 752, h = 480;
  const std::size_t stride = 768;  // padded rows
  const auto a = noisy_image(w, h, stride, rng);
  EXPECT_FALSE(d.is_repeat(a.data(), w, h, stride));  // first frame
  EXPECT_TRUE(d.is_repeat(a.data(), w, h, stride));   // the same buffer again
  int false_alarms = 0;
  for (int k = 0; k < 50; ++k) {
    const auto b = noisy_image(w, h, stride, rng);  // same scene, new read noise
    false_alarms += d.is_repeat(b.data(), w, h, stride) ? 1 : 0;
  }
  EXPECT_EQ(false_alarms, 0);
  // A size change is never a repeat; nor is a null image.
  EXPECT_FALSE(d.is_repeat(a.data(), w / 2, h / 2, stride));
  EXPECT_FALSE(d.is_repeat(nullptr, w, h, stride));
  d.reset();
  EXPECT_FALSE(d.is_repeat(a.data(), w, h, stride));
}

}  // namespace
}  // namespace vio::core
