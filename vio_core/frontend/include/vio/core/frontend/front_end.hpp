#pragma once
// The per-frame entry point of the visual front end (the part of a VINS-Mono / Basalt / OpenVINS style
// estimator that turns images into feature tracks):
//   1. illumination normalisation (optional CLAHE / histogram equalisation),
//   2. KLT from the previous frame with the gyro-predicted initial guess, forward-backward and border
//      checks,
//   3. 2-point RANSAC on the undistorted normalised tracks with the gyro rotation,
//   4. grid-bucketed Shi-Tomasi detection in cells lacking tracks,
//   5. cam0 -> cam1 matching when a second image is given.
// Each image's pyramid (with derivatives) is built once and serves the forward track, the backward
// check, the stereo pass and, carried over, the next frame's track. CLAHE and the Shi-Tomasi score
// are the front end's own (preallocated; the score only in the cells being filled). The pyramid
// and KLT calls of OpenCV still allocate a little (19 operator new per mono frame with
// cv::setNumThreads(1); ~750 with OpenCV's TBB pool, which is what most of the old ~975 was),
// measured in tests/vio_core/frontend_alloc_test rather than hidden. The caller should run OpenCV
// sequentially (cv::setNumThreads(1)) on its one RT thread: the front end is not faster with the
// pool (tests/vio_core/frontend_bench, cv_threads:-1) and the pool's workers are unpinned threads.
// Not thread-safe: one FrontEnd per camera stream, called from one thread.
#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "vio/core/camera/camera_calibration.hpp"
#include "vio/core/camera/camera_model.hpp"
#include "vio/core/camera/stereo_rig.hpp"
#include "vio/core/frontend/feature_detector.hpp"
#include "vio/core/frontend/front_end_config.hpp"
#include "vio/core/frontend/illumination_normalizer.hpp"
#include "vio/core/frontend/klt_tracker.hpp"
#include "vio/core/frontend/stereo_matcher.hpp"
#include "vio/core/frontend/tracked_frame.hpp"
#include "vio/core/frontend/two_point_ransac.hpp"

namespace vio::core {

class FrontEnd {
 public:
  // Monocular. Throws std::invalid_argument on an unusable calibration or config.
  FrontEnd(const FrontEndConfig& config, const CameraCalibration& cam0);
  // Stereo: cam1 images may then be passed to process().
  FrontEnd(const FrontEndConfig& config, const StereoRig& rig);

  // img0 (and *img1 when given and the front end is stereo): CV_8UC1 of the calibrated size.
  // R_c1_c0_prior: rotation of cam0 from the previous frame to this one, p_now = R * p_prev (from the
  // integrated gyro: R_c_i * R_i_now_i_prev * R_i_c). Ignored on the first frame. Throws
  // std::invalid_argument on a wrong image size/type or non-increasing t_ns.
  TrackedFrame process(int64_t t_ns, const cv::Mat& img0, const cv::Mat* img1, const Eigen::Matrix3d& R_c1_c0_prior);
  // Same, into a caller-owned frame whose vector is reused (no allocation once it has grown).
  void process(int64_t t_ns, const cv::Mat& img0, const cv::Mat* img1, const Eigen::Matrix3d& R_c1_c0_prior,
               TrackedFrame& out);

  bool is_stereo() const { return stereo_.has_value(); }
  const CameraModel& cam0() const { return cam0_; }
  const FrontEndConfig& config() const { return config_; }
  // Normalised (x0 previous, x1 current) pairs that the last RANSAC rejected (diagnostics, tests).
  const std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>>& last_ransac_outliers() const { return outliers_; }
  // The image the detector and tracker saw last (after illumination normalisation).
  const cv::Mat& last_normalized_image() const { return norm_cur_; }

 private:
  void check_image(const cv::Mat& img, const CameraModel& cam, const char* which) const;
  bool normalise(const Eigen::Vector2d& uv, Eigen::Vector2d& xy) const;

  FrontEndConfig config_;
  CameraModel cam0_;
  std::optional<CameraModel> cam1_;
  IlluminationNormalizer normalizer_;
  FeatureDetector detector_;
  KltTracker klt_;
  TwoPointRansac ransac_;
  std::optional<StereoMatcher> stereo_;

  bool has_previous_ = false;
  int64_t t_prev_ns_ = 0;
  uint64_t next_id_ = 0;

  cv::Mat norm_prev_, norm_cur_, norm_right_;
  std::vector<cv::Mat> pyr_prev_, pyr_cur_, pyr_right_;

  // Tracks of the previous frame (parallel arrays).
  std::vector<uint64_t> ids_;
  std::vector<int> lengths_;
  std::vector<cv::Point2f> pts_;
  std::vector<Eigen::Vector2d> xy_;
  // Scratch.
  std::vector<cv::Point2f> guess_;
  std::vector<TrackStatus> status_;
  std::vector<Eigen::Vector2d> x0_, x1_;
  std::vector<std::size_t> survivor_;
  std::vector<uint8_t> inlier_;
  std::vector<uint64_t> new_ids_;
  std::vector<int> new_lengths_;
  std::vector<cv::Point2f> new_pts_;
  std::vector<Eigen::Vector2d> new_xy_;
  std::vector<cv::Point2f> detected_;
  std::vector<StereoObservation> right_;
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> outliers_;
};

}  // namespace vio::core
