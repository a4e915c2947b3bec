#pragma once
// Contrast normalisation before detection and tracking, so that dark (short exposure, low light) and
// bright scenes give the corner detector comparable gradients. Brightness constancy between frames,
// which KLT assumes, is kept as long as the mapping changes slowly: CLAHE is local, so a global gain
// change mostly cancels (Zuiderveld, "Contrast Limited Adaptive Histogram Equalization", 1994).
#include <opencv2/core/mat.hpp>
#include <opencv2/imgproc.hpp>

#include "vio/core/frontend/front_end_config.hpp"

namespace vio::core {

class IlluminationNormalizer {
 public:
  explicit IlluminationNormalizer(const IlluminationConfig& config);

  // src: CV_8UC1. Returns src itself (no copy) when normalisation is off, else dst.
  const cv::Mat& apply(const cv::Mat& src, cv::Mat& dst) const;

 private:
  IlluminationConfig config_;
  cv::Ptr<cv::CLAHE> clahe_;
};

}  // namespace vio::core
