#pragma once
// Pyramidal Lucas-Kanade tracking (Bouguet, "Pyramidal implementation of the Lucas Kanade feature
// tracker", Intel 2000, as cv::calcOpticalFlowPyrLK) with a forward-backward check (Kalal et al.,
// "Forward-Backward Error", ICPR 2010): a point is kept only if tracking it back lands within
// max_fb_error_px of where it started. Image pyramids are built once per image and reused for the
// forward, backward and stereo passes.
#include <cstddef>
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "vio/core/frontend/front_end_config.hpp"

namespace vio::core {

enum class TrackStatus : uint8_t { kOk, kLost, kForwardBackward, kBorder };

class KltTracker {
 public:
  // Throws std::invalid_argument on an even or too small window, negative levels or thresholds.
  explicit KltTracker(const KltConfig& config);

  void build_pyramid(const cv::Mat& image, std::vector<cv::Mat>& pyramid) const;

  // Tracks pts0 (in pyr0) into pyr1. pts1 holds the initial guesses on entry (same size as pts0) and
  // the tracked positions on exit; status[k] says why point k was dropped, if it was.
  // max_fb_error_px and border_px override the config's (the stereo pass uses its own).
  void track(const std::vector<cv::Mat>& pyr0, const std::vector<cv::Mat>& pyr1, const std::vector<cv::Point2f>& pts0,
             std::vector<cv::Point2f>& pts1, std::vector<TrackStatus>& status, double max_fb_error_px,
             int border_px);

  const KltConfig& config() const { return config_; }

 private:
  KltConfig config_;
  cv::TermCriteria criteria_;
  std::vector<std::size_t> fwd_index_;     // points the forward pass kept
  std::vector<cv::Point2f> fwd_pts_, back_;  // their forward positions, backward results
  std::vector<uint8_t> fwd_ok_, bwd_ok_;
  std::vector<float> err_;
};

}  // namespace vio::core
