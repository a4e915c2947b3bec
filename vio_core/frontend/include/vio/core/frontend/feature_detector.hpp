#pragma once
// Grid-bucketed Shi-Tomasi corners. The image is split into cells; a cell that already holds its share
// of tracked features gets no new ones and no score computation, the others get their best local
// maxima of the min-eigenvalue score, each at least min_distance_px from every tracked or newly accepted feature (the mask idea
// of VINS-Mono's feature_tracker; the grid spreads features over the image, which conditions the
// visual-inertial problem better than clusters on the most textured object).
#include <cstddef>
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "vio/core/frontend/front_end_config.hpp"

namespace vio::core {

class FeatureDetector {
 public:
  // Throws std::invalid_argument on a non-positive grid, distance or max_features.
  FeatureDetector(const FeatureDetectorConfig& config, int width_px, int height_px);

  // Appends to `out` at most `max_new` corners of `image` (CV_8UC1, width x height), avoiding
  // `existing` (tracked features). Returns the number appended.
  std::size_t detect(const cv::Mat& image, const std::vector<cv::Point2f>& existing, std::size_t max_new,
                     std::vector<cv::Point2f>& out);

  const FeatureDetectorConfig& config() const { return config_; }

 private:
  struct Candidate {
    float score;
    int x;
    int y;
  };
  int cell_of(float x, float y) const;
  void score_region(const cv::Mat& image, int x0, int x1, int y0, int y1);

  FeatureDetectorConfig config_;
  int width_, height_;
  int cell_w_, cell_h_;
  std::size_t per_cell_;
  cv::Mat score_;  // CV_32F min eigenvalue, written only in the cells (plus a ring) being filled
  std::vector<int32_t> prod_;  // three rows of gradient products (xx, xy, yy)
  std::vector<int32_t> vsum_;  // their vertical 3-sums
  cv::Mat mask_;   // CV_8U, 0 = too close to a feature
  std::vector<int> cell_count_;
  std::vector<Candidate> candidates_;
};

}  // namespace vio::core
