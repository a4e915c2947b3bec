#include "vio/core/frontend/illumination_normalizer.hpp"

#include <stdexcept>

namespace vio::core {

IlluminationNormalizer::IlluminationNormalizer(const IlluminationConfig& config) : config_(config) {
  if (config_.mode == IlluminationNormalization::kClahe) {
    if (!(config_.clahe_clip_limit > 0.0) || config_.clahe_tiles < 1) {
      throw std::invalid_argument("front end illumination: clahe_clip_limit must be > 0 and clahe_tiles >= 1");
    }
    clahe_ = cv::createCLAHE(config_.clahe_clip_limit, cv::Size(config_.clahe_tiles, config_.clahe_tiles));
  }
}

const cv::Mat& IlluminationNormalizer::apply(const cv::Mat& src, cv::Mat& dst) const {
  switch (config_.mode) {
    case IlluminationNormalization::kNone:
      return src;
    case IlluminationNormalization::kClahe:
      clahe_->apply(src, dst);
      return dst;
    case IlluminationNormalization::kHistogramEqualize:
      cv::equalizeHist(src, dst);
      return dst;
  }
  return src;
}

}  // namespace vio::core
