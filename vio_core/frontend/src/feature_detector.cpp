#include "vio/core/frontend/feature_detector.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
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
  score_.setTo(cv::Scalar(0.0));
  prod_.assign(9 * static_cast<std::size_t>(cell_w_ + 4), 0);
  vsum_.assign(3 * static_cast<std::size_t>(cell_w_ + 4), 0);
}

// Shi-Tomasi score of cornerMinEigenVal(image, 3, 3) (3x3 Sobel, unnormalised 3x3 box sum of the
// gradient products, smaller eigenvalue of [A B; B C]), in integers: Sobel of 8-bit data is exact
// in int16 and a 3x3 sum of products (|.| <= 9 * 1020^2) in int32, so only the last step is floating
// point, as lambda_min = det / lambda_max (no cancellation for edge-like pixels). OpenCV's scale
// 1 / (4 * 3 * 255) per derivative (corner.cpp, cornerEigenValsVecs) is applied to keep min_score's
// meaning. Pixels with min(A, C) below the floor score 0 without the square root: lambda_min <=
// min(A, C), and a zero never changes the 3x3-maximum test of a pixel above the floor. Written for
// rows [y0, y1) and columns [x0, x1) of score_, which must lie >= 2 px inside the image.
void FeatureDetector::score_region(const cv::Mat& image, int x0, int x1, int y0, int y1) {
  const int w = x1 - x0;
  const auto ws = static_cast<std::size_t>(w);
  constexpr double kScale = 1.0 / (4.0 * 3.0 * 255.0);
  const double scale2 = kScale * kScale;
  const auto floor_int = static_cast<int32_t>(std::max(0.0, config_.min_score / scale2));
  // Gradient products of image rows y-1, y, y+1 (a ring of three row buffers), columns x0-1 .. x1.
  const auto products = [&](int y, std::size_t slot) {
    const uint8_t* up = image.ptr<uint8_t>(y - 1);
    const uint8_t* row = image.ptr<uint8_t>(y);
    const uint8_t* dn = image.ptr<uint8_t>(y + 1);
    int32_t* xx = &prod_[slot * 3 * (ws + 2)];
    int32_t* xy = xx + (ws + 2);
    int32_t* yy = xy + (ws + 2);
    for (int i = 0; i < w + 2; ++i) {
      const int x = x0 - 1 + i;
      const int32_t dx = (up[x + 1] - up[x - 1]) + 2 * (row[x + 1] - row[x - 1]) + (dn[x + 1] - dn[x - 1]);
      const int32_t dy = (dn[x - 1] - up[x - 1]) + 2 * (dn[x] - up[x]) + (dn[x + 1] - up[x + 1]);
      xx[i] = dx * dx;
      xy[i] = dx * dy;
      yy[i] = dy * dy;
    }
  };
  products(y0 - 1, 0);
  products(y0, 1);
  for (int y = y0; y < y1; ++y) {
    products(y + 1, static_cast<std::size_t>(y - y0 + 2) % 3);
    const int32_t* r0 = &prod_[0];
    const int32_t* r1 = &prod_[3 * (ws + 2)];
    const int32_t* r2 = &prod_[6 * (ws + 2)];
    // Vertical sums (order of the three rows is irrelevant), then horizontal 3-sums.
    for (std::size_t i = 0; i < 3 * (ws + 2); ++i) vsum_[i] = r0[i] + r1[i] + r2[i];
    const int32_t* sxx = &vsum_[0];
    const int32_t* sxy = sxx + (ws + 2);
    const int32_t* syy = sxy + (ws + 2);
    float* out = score_.ptr<float>(y) + x0;
    for (std::size_t i = 0; i < ws; ++i) {
      const int32_t A = sxx[i] + sxx[i + 1] + sxx[i + 2];
      const int32_t C = syy[i] + syy[i + 1] + syy[i + 2];
      if (std::min(A, C) < floor_int) {
        out[i] = 0.0F;
        continue;
      }
      const int32_t B = sxy[i] + sxy[i + 1] + sxy[i + 2];
      const double a = A, c = C, bb = B;
      const double half_diff = 0.5 * (a - c);
      const double lambda_max = 0.5 * (a + c) + std::sqrt(half_diff * half_diff + bb * bb);
      const double det = a * c - bb * bb;
      out[i] = lambda_max > 0.0 ? static_cast<float>(scale2 * det / lambda_max) : 0.0F;
    }
  }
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
  std::size_t added = 0;
  const int b = std::max(config_.border_px, 3);  // the score reads 3 px around a candidate
  for (int cy = 0; cy < config_.grid_rows && added < max_new; ++cy) {
    for (int cx = 0; cx < config_.grid_cols && added < max_new; ++cx) {
      const std::size_t cell = static_cast<std::size_t>(cy * config_.grid_cols + cx);
      const std::size_t have = static_cast<std::size_t>(cell_count_[cell]);
      if (have >= per_cell_) continue;
      const int x0 = std::max(cx * cell_w_, b), x1 = std::min((cx + 1) * cell_w_, width_ - b);
      const int y0 = std::max(cy * cell_h_, b), y1 = std::min((cy + 1) * cell_h_, height_ - b);
      if (x0 >= x1 || y0 >= y1) continue;
      // Scores of the cell and a 1 px ring (its 3x3 maxima test reads the neighbours).
      score_region(image, x0 - 1, x1 + 1, y0 - 1, y1 + 1);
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
