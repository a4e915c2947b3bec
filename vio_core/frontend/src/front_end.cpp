#include "vio/core/frontend/front_end.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "vio/core/frontend/pixel_prediction.hpp"

namespace vio::core {

namespace {

std::size_t capacity_of(const FrontEndConfig& c) { return c.detector.max_features + 16; }

}  // namespace

FrontEnd::FrontEnd(const FrontEndConfig& config, const CameraCalibration& cam0)
    : config_(config),
      cam0_(cam0),
      normalizer_(config.illumination),
      detector_(config.detector, cam0.width_px, cam0.height_px),
      klt_(config.klt),
      ransac_(config.ransac, cam0.fx_px, capacity_of(config)) {
  if (!(config_.redetect_fraction > 0.0 && config_.redetect_fraction <= 1.0)) {
    throw std::invalid_argument("front end: redetect_fraction must be in (0, 1]");
  }
  const std::size_t cap = capacity_of(config_);
  for (auto* v : {&ids_, &new_ids_}) v->reserve(cap);
  for (auto* v : {&lengths_, &new_lengths_}) v->reserve(cap);
  for (auto* v : {&pts_, &guess_, &new_pts_, &detected_}) v->reserve(cap);
  for (auto* v : {&xy_, &x0_, &x1_, &new_xy_}) v->reserve(cap);
  status_.reserve(cap);
  survivor_.reserve(cap);
  inlier_.reserve(cap);
  right_.reserve(cap);
  outliers_.reserve(cap);
}

FrontEnd::FrontEnd(const FrontEndConfig& config, const StereoRig& rig) : FrontEnd(config, rig.cam0) {
  cam1_.emplace(rig.cam1);
  stereo_.emplace(config_.stereo, config_.klt, cam0_, *cam1_, rig.T_c1_c0());
}

void FrontEnd::check_image(const cv::Mat& img, const CameraModel& cam, const char* which) const {
  if (img.type() != CV_8UC1 || img.cols != cam.width_px() || img.rows != cam.height_px()) {
    throw std::invalid_argument(std::string("front end: ") + which + " image must be CV_8UC1 " +
                                std::to_string(cam.width_px()) + "x" + std::to_string(cam.height_px()) + ", got " +
                                std::to_string(img.cols) + "x" + std::to_string(img.rows) + " type " +
                                std::to_string(img.type()));
  }
}

bool FrontEnd::normalise(const Eigen::Vector2d& uv, Eigen::Vector2d& xy) const {
  return cam0_.undistort_to_normalised(uv, xy);
}

TrackedFrame FrontEnd::process(int64_t t_ns, const cv::Mat& img0, const cv::Mat* img1,
                               const Eigen::Matrix3d& R_c1_c0_prior) {
  TrackedFrame out;
  process(t_ns, img0, img1, R_c1_c0_prior, out);
  return out;
}

void FrontEnd::process(int64_t t_ns, const cv::Mat& img0, const cv::Mat* img1, const Eigen::Matrix3d& R_c1_c0_prior,
                       TrackedFrame& out) {
  check_image(img0, cam0_, "cam0");
  if (img1 != nullptr && stereo_) check_image(*img1, *cam1_, "cam1");
  if (has_previous_ && t_ns <= t_prev_ns_) {
    throw std::invalid_argument("front end: frame time " + std::to_string(t_ns) + " ns is not after the previous " +
                                std::to_string(t_prev_ns_) + " ns");
  }
  if (!R_c1_c0_prior.allFinite()) throw std::invalid_argument("front end: R_c1_c0_prior is not finite");
  FrontEndStats stats;

  std::swap(norm_prev_, norm_cur_);
  std::swap(pyr_prev_, pyr_cur_);
  const cv::Mat& img = normalizer_.apply(img0, norm_cur_);
  klt_.build_pyramid(img, pyr_cur_);

  // 1. Tracks from the previous frame.
  new_ids_.clear();
  new_lengths_.clear();
  new_pts_.clear();
  new_xy_.clear();
  outliers_.clear();
  if (has_previous_ && !pts_.empty()) {
    stats.previous = pts_.size();
    if (config_.klt.use_rotation_prior) {
      predict_pixels_under_rotation(cam0_, R_c1_c0_prior, pts_, guess_);
    } else {
      guess_ = pts_;
    }
    klt_.track(pyr_prev_, pyr_cur_, pts_, guess_, status_, config_.klt.max_fb_error_px, config_.klt.border_px);
    survivor_.clear();
    x0_.clear();
    x1_.clear();
    for (std::size_t k = 0; k < pts_.size(); ++k) {
      switch (status_[k]) {
        case TrackStatus::kOk: break;
        case TrackStatus::kLost: continue;
        case TrackStatus::kForwardBackward: ++stats.fb_rejected; continue;
        case TrackStatus::kBorder: ++stats.border_rejected; continue;
      }
      Eigen::Vector2d xy;
      if (!normalise({guess_[k].x, guess_[k].y}, xy)) continue;
      survivor_.push_back(k);
      x0_.push_back(xy_[k]);
      x1_.push_back(xy);
    }
    stats.klt_tracked = survivor_.size();
    if (config_.ransac.enabled) {
      ransac_.run(R_c1_c0_prior, x0_, x1_, inlier_);
    } else {
      inlier_.assign(survivor_.size(), 1);
    }
    for (std::size_t s = 0; s < survivor_.size(); ++s) {
      if (inlier_[s] == 0) {
        ++stats.ransac_outliers;
        outliers_.emplace_back(x0_[s], x1_[s]);
        continue;
      }
      const std::size_t k = survivor_[s];
      new_ids_.push_back(ids_[k]);
      new_lengths_.push_back(lengths_[k] + 1);
      new_pts_.push_back(guess_[k]);
      new_xy_.push_back(x1_[s]);
    }
  }
  stats.tracked = new_pts_.size();

  // 2. New features where tracks are missing.
  const std::size_t max_f = config_.detector.max_features;
  if (static_cast<double>(new_pts_.size()) < config_.redetect_fraction * static_cast<double>(max_f)) {
    detected_.clear();
    detector_.detect(img, new_pts_, max_f - new_pts_.size(), detected_);
    for (const cv::Point2f& p : detected_) {
      Eigen::Vector2d xy;
      if (!normalise({p.x, p.y}, xy)) continue;
      new_ids_.push_back(next_id_++);
      new_lengths_.push_back(1);
      new_pts_.push_back(p);
      new_xy_.push_back(xy);
      ++stats.detected;
    }
  }

  // 3. Stereo.
  const bool do_stereo = stereo_.has_value() && img1 != nullptr;
  if (do_stereo) {
    const cv::Mat& right = normalizer_.apply(*img1, norm_right_);
    klt_.build_pyramid(right, pyr_right_);
    stats.stereo_attempted = new_pts_.size();
    stats.stereo_matched = stereo_->match(pyr_cur_, pyr_right_, new_pts_, new_xy_, right_);
  }

  // 4. Output and state for the next frame.
  out.t_ns = t_ns;
  out.features.resize(new_pts_.size());
  for (std::size_t k = 0; k < new_pts_.size(); ++k) {
    TrackedFeature& f = out.features[k];
    f.id = new_ids_[k];
    f.uv_px = Eigen::Vector2d(new_pts_[k].x, new_pts_[k].y);
    f.xy = new_xy_[k];
    f.bearing_c = new_xy_[k].homogeneous().normalized();
    f.track_length = new_lengths_[k];
    f.right = do_stereo ? right_[k] : StereoObservation{};
  }
  out.stats = stats;
  std::swap(ids_, new_ids_);
  std::swap(lengths_, new_lengths_);
  std::swap(pts_, new_pts_);
  std::swap(xy_, new_xy_);
  has_previous_ = true;
  t_prev_ns_ = t_ns;
}

}  // namespace vio::core
