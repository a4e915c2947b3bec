#include "vio/core/frontend/feature_detector.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

#include <opencv2/imgproc.hpp>

namespace vio::core {

FeatureDetector::FeatureDetector(const FeatureDetectorConfig& config, int width_px, int height_px)
    : config_(config), width_(width_px), height_(height_px) {
  if (config_.grid_cols < 1 || config_.grid_rows < 1 || config_.max_features < 1 || config_.min_distance_px < 1 ||
      config_.border_px < 1 || width_px <= 2 * config_.border_px || height_px <= 2 * config_.border_px) {
    throw std::invalid_argument(
        "front end detector: need grid_cols, grid_rows, max_features, min_distance_px, border_px >= 1 and an image "
        "larger than twice the border (got " +
        std::to_string(width_px) + "x" + std::to_string(height_px) + ")");
  }
  cell_w_ = (width_ + config_.grid_cols - 1) / config_.grid_cols;
  cell_h_ = (height_ + config_.grid_rows - 1) / config_.grid_rows;
  const std::size_t cells = static_cast<std::size_t>(config_.grid_cols * config_.grid_rows);
  per_cell_ = (config_.max_features + cells - 1) / cells;
  score_.create(height_, width_, CV_32F);
  mask_.create(height_, width_, CV_8U);
  cell_count_.assign(cells, 0);
  candidates_.reserve(static_cast<std::size_t>(cell_w_ * cell_h_));
}

int FeatureDetector::cell_of(float x, float y) const {
  const int cx = std::clamp(static_cast<int>(x) / cell_w_, 0, config_.grid_cols - 1);
  const int cy = std::clamp(static_cast<int>(y) / cell_h_, 0, config_.grid_rows - 1);
  return cy * config_.grid_cols + cx;
}

std::size_t FeatureDetector::detect(const cv::Mat& image, const std::vector<cv::Point2f>& existing,
                                    std::size_t max_new, std::vector<cv::Point2f>& out) {
  if (image.type() != CV_8UC1 || image.cols != width_ || image.rows != height_) {
    throw std::invalid_argument("front end detector: expected a " + std::to_string(width_) + "x" +
                                std::to_string(height_) + " CV_8UC1 image, got " + std::to_string(image.cols) + "x" +
                                std::to_string(image.rows) + " type " + std::to_string(image.type()));
  }
  if (max_new == 0) return 0;
  const int r = config_.min_distance_px;
  mask_.setTo(cv::Scalar(255));
  std::fill(cell_count_.begin(), cell_count_.end(), 0);
  for (const cv::Point2f& p : existing) {
    cv::circle(mask_, cv::Point(cvRound(p.x), cvRound(p.y)), r, cv::Scalar(0), cv::FILLED);
    ++cell_count_[static_cast<std::size_t>(cell_of(p.x, p.y))];
  }
  // Shi-Tomasi score over the whole image once: 3x3 block, 3x3 Sobel (what goodFeaturesToTrack uses).
  cv::cornerMinEigenVal(image, score_, 3, 3);

  std::size_t added = 0;
  const int b = config_.border_px;
  for (int cy = 0; cy < config_.grid_rows && added < max_new; ++cy) {
    for (int cx = 0; cx < config_.grid_cols && added < max_new; ++cx) {
      const std::size_t cell = static_cast<std::size_t>(cy * config_.grid_cols + cx);
      const std::size_t have = static_cast<std::size_t>(cell_count_[cell]);
      if (have >= per_cell_) continue;
      const int x0 = std::max(cx * cell_w_, b), x1 = std::min((cx + 1) * cell_w_, width_ - b);
      const int y0 = std::max(cy * cell_h_, b), y1 = std::min((cy + 1) * cell_h_, height_ - b);
      // Local maxima (3x3) of the score inside the cell, above the absolute floor.
      candidates_.clear();
      float cell_best = 0.0F;
      for (int y = y0; y < y1; ++y) {
        const float* up = score_.ptr<float>(y - 1);
        const float* row = score_.ptr<float>(y);
        const float* dn = score_.ptr<float>(y + 1);
        const uint8_t* m = mask_.ptr<uint8_t>(y);
        for (int x = x0; x < x1; ++x) {
          const float s = row[x];
          if (s < static_cast<float>(config_.min_score) || m[x] == 0) continue;
          if (s < row[x - 1] || s < row[x + 1] || s < up[x - 1] || s < up[x] || s < up[x + 1] || s < dn[x - 1] ||
              s < dn[x] || s < dn[x + 1]) {
            continue;
          }
          candidates_.push_back({s, x, y});
          cell_best = std::max(cell_best, s);
        }
      }
      if (candidates_.empty()) continue;
      std::sort(candidates_.begin(), candidates_.end(),
                [](const Candidate& a, const Candidate& c) { return a.score > c.score; });
      const float floor = static_cast<float>(config_.quality) * cell_best;
      std::size_t want = std::min(per_cell_ - have, max_new - added);
      for (const Candidate& c : candidates_) {
        if (want == 0 || c.score < floor) break;
        if (mask_.at<uint8_t>(c.y, c.x) == 0) continue;  // too close to a feature accepted above
        out.emplace_back(static_cast<float>(c.x), static_cast<float>(c.y));
        cv::circle(mask_, cv::Point(c.x, c.y), r, cv::Scalar(0), cv::FILLED);
        ++added;
        --want;
      }
    }
  }
  return added;
}

}  // namespace vio::core
