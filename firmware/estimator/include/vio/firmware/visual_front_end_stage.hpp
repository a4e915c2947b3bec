#pragma once
// VisualFrontEndStage: the per-frame image work of the visual-inertial estimator, as a FrameStage
// the pipeline runs on its own front-end thread (or the estimator calls inline): frozen-frame check,
// then the front end (gyro-predicted KLT, detection, RANSAC, stereo) into a result slot.
//
// The gyro prior integrates the stage's own copy of the IMU between the two frames' times with
// the newest gyro bias the estimator published (read lock-free from its LatestValue), so the stage
// shares no state with the estimator thread.
#include <array>
#include <atomic>
#include <cstdint>

#include "vio/core/camera/camera_calibration.hpp"
#include "vio/core/camera/imu_noise.hpp"
#include "vio/core/estimator/imu_sample_buffer.hpp"
#include "vio/core/frontend/front_end.hpp"
#include "vio/core/frontend/front_end_config.hpp"
#include "vio/core/frontend/frozen_frame_detector.hpp"
#include "vio/core/imu/imu_preintegrator.hpp"
#include "vio/firmware/frame_stage.hpp"
#include "vio/firmware/state_snapshot.hpp"
#include "vio/rt/latest_value.hpp"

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

  // cam1: stereo (frames with two views are matched cam0 -> cam1). bias_source: the estimator's
  // output, for the gyro bias. Throws std::invalid_argument on unusable calibration/configuration.
  VisualFrontEndStage(const core::FrontEndConfig& config, const core::ImuNoise& noise,
                      const core::CameraCalibration& cam0, const core::CameraCalibration* cam1,
                      const rt::LatestValue<StateSnapshot>& bias_source);

  std::size_t slot_count() const noexcept override { return kSlots; }
  void on_imu(const hal::ImuSample& sample) noexcept override;
  void process(const hal::Frame& frame, std::size_t slot) noexcept override;
  // The slot's result; the reader's (estimator thread) between hand-off and give-back.
  const FrontEndResult& result(std::size_t slot) const { return results_[slot]; }
  // The camera-IMU time offset the gyro rotation prior uses (t_imu = t_cam + td): the calibration's
  // until the estimator's online estimate is set (any thread).
  void set_time_offset_ns(std::int64_t td_ns) noexcept { td_ns_.store(td_ns, std::memory_order_relaxed); }

 private:
  Eigen::Matrix3d gyro_rotation(std::int64_t t0_ns, std::int64_t t1_ns);

  core::CameraCalibration cam0_;
  bool stereo_ = false;
  const rt::LatestValue<StateSnapshot>& bias_source_;
  core::FrozenFrameDetector frozen_;
  core::FrontEnd front_end_;
  core::ImuSampleBuffer gyro_;
  core::ImuPreintegrator scratch_;
  std::array<FrontEndResult, kSlots> results_;
  std::int64_t t_prev_frame_imu_ns_ = 0;
  bool have_prev_frame_ = false;
  std::atomic<std::int64_t> td_ns_{0};
};

}  // namespace vio::firmware
