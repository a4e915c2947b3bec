#pragma once
// VisualFrontEndStage: the per-frame image work of the visual-inertial estimator, as a FrameStage
// the pipeline runs on its own front-end thread (or the estimator calls inline): frozen-frame check,
// then the front end (gyro-predicted KLT, detection, RANSAC, stereo) into a result slot.
//
// The gyro prior integrates the stage's own copy of the IMU between the two frames' times with the
// gyro bias (and camera-IMU time offset) the estimator had right after it used the result of the
// frame kLagFrames before this one (after_result()). Not the newest it has: how far the estimator is
// behind the front-end thread varies from run to run, and the newest value would make a replay's
// tracks, and so its trajectory, differ between runs of the same recording. kLagFrames = kSlots
// makes that value always there without waiting: the front end can only take a slot for frame m
// once the estimator has given back the slot of frame m - kSlots, after its after_result() (the
// slot ring's release/acquire orders the two).
#include <array>
#include <cstdint>

#include "vio/core/camera/camera_calibration.hpp"
#include "vio/core/camera/imu_noise.hpp"
#include "vio/core/estimator/imu_sample_buffer.hpp"
#include "vio/core/frontend/front_end.hpp"
#include "vio/core/frontend/front_end_config.hpp"
#include "vio/core/frontend/frozen_frame_detector.hpp"
#include "vio/core/imu/imu_preintegrator.hpp"
#include "vio/firmware/frame_stage.hpp"

namespace vio::firmware {

enum class FrontEndVerdict : std::uint8_t {
  tracked,   // `tracked` holds the frame's features
  rejected,  // not usable: wrong format or size, time going backwards
  frozen,    // the previous image again (a stuck sensor): no visual information
};

struct FrontEndResult {
  FrontEndVerdict verdict = FrontEndVerdict::rejected;
  std::int64_t t_ns = 0;  // the frame's time stamp (camera clock)
  core::TrackedFrame tracked;
};

class VisualFrontEndStage final : public FrameStage {
 public:
  static constexpr std::size_t kSlots = 3;  // one being written, one queued, one being read
  static constexpr std::size_t kLagFrames = kSlots;

  // cam1: stereo (frames with two views are matched cam0 -> cam1). Throws std::invalid_argument on
  // unusable calibration/configuration.
  VisualFrontEndStage(const core::FrontEndConfig& config, const core::ImuNoise& noise,
                      const core::CameraCalibration& cam0, const core::CameraCalibration* cam1);

  std::size_t slot_count() const noexcept override { return kSlots; }
  void on_imu(const hal::ImuSample& sample) noexcept override;
  void process(const hal::Frame& frame, std::size_t slot) noexcept override;
  // The slot's result; the reader's (estimator thread) between hand-off and give-back.
  const FrontEndResult& result(std::size_t slot) const { return results_[slot]; }
  // The estimator thread, once after using each result (every process() call's, in order): its gyro
  // bias and camera-IMU time offset (t_imu = t_cam + td) then, for the frame kLagFrames later. The
  // first kLagFrames frames use a zero bias and the calibration's td.
  void after_result(const Eigen::Vector3d& gyro_bias_rps, std::int64_t td_ns) noexcept;

 private:
  struct EstimatorCalibration {
    Eigen::Vector3d gyro_bias_rps = Eigen::Vector3d::Zero();
    std::int64_t td_ns = 0;
  };
  // Entries of after_result(), by result index modulo kHistory: the estimator writes entry n + kHistory
  // only after using result n + kHistory, which this thread produces after reading entry n.
  static constexpr std::size_t kHistory = 2 * kLagFrames + 2;

  Eigen::Matrix3d gyro_rotation(std::int64_t t0_ns, std::int64_t t1_ns, const Eigen::Vector3d& gyro_bias_rps);

  core::CameraCalibration cam0_;
  bool stereo_ = false;
  std::int64_t td_calibration_ns_ = 0;
  std::array<EstimatorCalibration, kHistory> after_{};
  std::uint64_t results_used_ = 0;  // estimator thread
  std::uint64_t processed_ = 0;     // front-end thread
  core::FrozenFrameDetector frozen_;
  core::FrontEnd front_end_;
  core::ImuSampleBuffer gyro_;
  core::ImuPreintegrator scratch_;
  std::array<FrontEndResult, kSlots> results_;
  std::int64_t t_prev_frame_imu_ns_ = 0;
  bool have_prev_frame_ = false;
};

}  // namespace vio::firmware
