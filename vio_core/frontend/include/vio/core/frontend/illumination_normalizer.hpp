#pragma once
// Contrast normalisation before detection and tracking, so that dark (short exposure, low light) and
// bright scenes give the corner detector comparable gradients. Brightness constancy between frames,
// which KLT assumes, is kept as long as the mapping changes slowly: CLAHE is local, so a global gain
// change mostly cancels (Zuiderveld, "Contrast Limited Adaptive Histogram Equalization", 1994).
#include <cstdint>
#include <vector>

#include <opencv2/core/mat.hpp>
#include <opencv2/imgproc.hpp>

#include "vio/core/frontend/front_end_config.hpp"

namespace vio::core {

class IlluminationNormalizer {
 public:
  explicit IlluminationNormalizer(const IlluminationConfig& config);

  // src: CV_8UC1. Returns src itself (no copy) when normalisation is off, else dst. Not const: the
  // CLAHE tables are scratch reused between calls (no allocation once the image size is known).
  const cv::Mat& apply(const cv::Mat& src, cv::Mat& dst);

 private:
  void prepare(int width, int height);
  void clahe(const cv::Mat& src, cv::Mat& dst);

  IlluminationConfig config_;
  int width_ = 0, height_ = 0, tile_w_ = 0, tile_h_ = 0;
  std::vector<uint8_t> lut_;  // tiles x tiles x 256
  // Per column / row: first and second tile (columns as LUT offsets) and the second's weight.
  std::vector<int> col_tile1_, col_tile2_, row_tile1_, row_tile2_;
  std::vector<float> col_w_, row_w_;
};

}  // namespace vio::core
