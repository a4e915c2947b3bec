#include "vio/core/frontend/klt_tracker.hpp"

#include <algorithm>
#include <stdexcept>

#include <opencv2/video/tracking.hpp>

namespace vio::core {

KltTracker::KltTracker(const KltConfig& config)
    : config_(config),
      criteria_(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, config.max_iterations, config.epsilon_px) {
  if (config_.window_px < 5 || config_.window_px % 2 == 0 || config_.pyramid_levels < 0 ||
      config_.max_iterations < 1 || !(config_.epsilon_px > 0.0) || !(config_.max_fb_error_px > 0.0) ||
      config_.border_px < 0 || config_.backward_pyramid_levels < -1) {
    throw std::invalid_argument(
        "front end klt: window_px must be odd and >= 5, pyramid_levels >= 0, max_iterations >= 1, epsilon_px > 0, "
        "max_fb_error_px > 0, border_px >= 0, backward_pyramid_levels >= -1");
  }
}

void KltTracker::build_pyramid(const cv::Mat& image, std::vector<cv::Mat>& pyramid) const {
  cv::buildOpticalFlowPyramid(image, pyramid, cv::Size(config_.window_px, config_.window_px), config_.pyramid_levels);
}

void KltTracker::track(const std::vector<cv::Mat>& pyr0, const std::vector<cv::Mat>& pyr1,
                       const std::vector<cv::Point2f>& pts0, std::vector<cv::Point2f>& pts1,
                       std::vector<TrackStatus>& status, double max_fb_error_px, int border_px) {
  const std::size_t n = pts0.size();
  status.assign(n, TrackStatus::kOk);
  if (n == 0) return;
  const cv::Size win(config_.window_px, config_.window_px);
  cv::calcOpticalFlowPyrLK(pyr0, pyr1, pts0, pts1, fwd_ok_, err_, win, config_.pyramid_levels, criteria_,
                           cv::OPTFLOW_USE_INITIAL_FLOW);
  // The round trip only for the points the forward pass kept (the lost ones need no check).
  const cv::Size size = pyr1.front().size();
  const float b = static_cast<float>(border_px);
  fwd_index_.clear();
  fwd_pts_.clear();
  back_.clear();
  for (std::size_t k = 0; k < n; ++k) {
    if (fwd_ok_[k] == 0) {
      status[k] = TrackStatus::kLost;
      continue;
    }
    fwd_index_.push_back(k);
    fwd_pts_.push_back(pts1[k]);
    back_.push_back(pts0[k]);  // backward guess: the start point (the round trip should return there)
  }
  if (fwd_index_.empty()) return;
  const int back_levels = config_.backward_pyramid_levels < 0 ? config_.pyramid_levels
                                                             : std::min(config_.backward_pyramid_levels, config_.pyramid_levels);
  cv::calcOpticalFlowPyrLK(pyr1, pyr0, fwd_pts_, back_, bwd_ok_, err_, win, back_levels, criteria_,
                           cv::OPTFLOW_USE_INITIAL_FLOW);
  const double max_fb2 = max_fb_error_px * max_fb_error_px;
  for (std::size_t j = 0; j < fwd_index_.size(); ++j) {
    const std::size_t k = fwd_index_[j];
    if (bwd_ok_[j] == 0) {
      status[k] = TrackStatus::kLost;
      continue;
    }
    const cv::Point2f d = back_[j] - pts0[k];
    if (static_cast<double>(d.dot(d)) > max_fb2) {
      status[k] = TrackStatus::kForwardBackward;
      continue;
    }
    const cv::Point2f& p = pts1[k];
    if (!(p.x >= b && p.y >= b && p.x <= static_cast<float>(size.width - 1) - b &&
          p.y <= static_cast<float>(size.height - 1) - b)) {
      status[k] = TrackStatus::kBorder;
    }
  }
}

}  // namespace vio::core
