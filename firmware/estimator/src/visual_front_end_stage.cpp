#include "vio/firmware/visual_front_end_stage.hpp"

#include <cmath>
#include <exception>

#include <opencv2/core.hpp>

namespace vio::firmware {
namespace {

core::FrontEnd make_front_end(const core::FrontEndConfig& config, const core::CameraCalibration& cam0,
                              const core::CameraCalibration* cam1) {
  if (cam1 == nullptr) return core::FrontEnd(config, cam0);
  return core::FrontEnd(config, core::StereoRig{cam0, *cam1});
}

// Two seconds at 1 kHz: more than any gap between two frames the front end would still predict over.
constexpr std::size_t kGyroBufferSamples = 2048;

}  // namespace

VisualFrontEndStage::VisualFrontEndStage(const core::FrontEndConfig& config, const core::ImuNoise& noise,
                                         const core::CameraCalibration& cam0, const core::CameraCalibration* cam1)
    : cam0_(cam0),
      stereo_(cam1 != nullptr),
      td_calibration_ns_(static_cast<std::int64_t>(std::llround(cam0.td_s * 1e9))),
      front_end_(make_front_end(config, cam0, cam1)),
      gyro_(kGyroBufferSamples),
      scratch_(noise) {
  for (FrontEndResult& r : results_) r.tracked.features.reserve(2 * config.detector.max_features + 16);
}

void VisualFrontEndStage::on_imu(const hal::ImuSample& s) noexcept {
  core::ImuMeasurement m;
  m.t_ns = s.t_ns;
  m.gyro_rps = Eigen::Vector3d(s.gyro_rps[0], s.gyro_rps[1], s.gyro_rps[2]);
  m.accel_mps2 = Eigen::Vector3d(s.accel_mps2[0], s.accel_mps2[1], s.accel_mps2[2]);
  if (m.gyro_rps.allFinite() && m.accel_mps2.allFinite()) gyro_.push(m);
}

void VisualFrontEndStage::after_result(const Eigen::Vector3d& gyro_bias_rps, std::int64_t td_ns) noexcept {
  EstimatorCalibration& e = after_[results_used_ % kHistory];
  e.gyro_bias_rps = gyro_bias_rps;
  e.td_ns = td_ns;
  ++results_used_;
}

Eigen::Matrix3d VisualFrontEndStage::gyro_rotation(std::int64_t t0_ns, std::int64_t t1_ns,
                                                   const Eigen::Vector3d& gyro_bias_rps) {
  if (t1_ns <= t0_ns) return Eigen::Matrix3d::Identity();
  core::ImuBias bias;  // the accelerometer's does not enter the rotation
  bias.gyro_rps = gyro_bias_rps;
  if (!gyro_.preintegrate(t0_ns, t1_ns, bias, scratch_)) return Eigen::Matrix3d::Identity();
  return scratch_.delta_R();
}

void VisualFrontEndStage::process(const hal::Frame& frame, std::size_t slot) noexcept {
  // The estimator's bias and td of kLagFrames results ago (the header says why not the newest).
  const std::uint64_t index = processed_++;
  EstimatorCalibration cal;
  cal.td_ns = td_calibration_ns_;
  if (index >= kLagFrames) cal = after_[(index - kLagFrames) % kHistory];
  FrontEndResult& out = results_[slot];
  out.t_ns = frame.info.t_ns;
  out.verdict = FrontEndVerdict::rejected;
  if (frame.info.format != hal::PixelFormat::grey8 || frame.data == nullptr ||
      frame.size_bytes < static_cast<std::size_t>(frame.info.stride_bytes) * frame.info.height) {
    return;
  }
  if (frozen_.is_repeat(frame.data, static_cast<int>(frame.info.width), static_cast<int>(frame.info.height),
                        frame.info.stride_bytes)) {
    out.verdict = FrontEndVerdict::frozen;
    return;
  }
  // A header over the driver's buffer: no copy. The front end only reads it.
  const cv::Mat img(static_cast<int>(frame.info.height), static_cast<int>(frame.info.width), CV_8UC1,
                    const_cast<std::uint8_t*>(frame.data), frame.info.stride_bytes);
  const std::int64_t t_imu = frame.info.t_ns + cal.td_ns;
  // The rotation prior for KLT: the camera's rotation between the frames, R_c1_c0 = R_i_c^T R_i0_i1^T R_i_c.
  Eigen::Matrix3d R_c1_c0 = Eigen::Matrix3d::Identity();
  if (have_prev_frame_) {
    const Eigen::Matrix3d R_i0_i1 = gyro_rotation(t_prev_frame_imu_ns_, t_imu, cal.gyro_bias_rps);
    const Eigen::Matrix3d R_i_c = cam0_.T_i_c.linear();
    R_c1_c0 = R_i_c.transpose() * R_i0_i1.transpose() * R_i_c;
  }
  // The second view of a stereo frame, also without a copy.
  const bool two_views = stereo_ && frame.info.views == 2 &&
                         frame.size_bytes >= static_cast<std::size_t>(frame.info.view_offset_bytes) +
                                                 static_cast<std::size_t>(frame.info.stride_bytes) * frame.info.height;
  const cv::Mat img1 = two_views ? cv::Mat(static_cast<int>(frame.info.height), static_cast<int>(frame.info.width), CV_8UC1,
                                           const_cast<std::uint8_t*>(frame.data) + frame.info.view_offset_bytes,
                                           frame.info.stride_bytes)
                                 : cv::Mat();
  try {
    front_end_.process(frame.info.t_ns, img, two_views ? &img1 : nullptr, R_c1_c0, out.tracked);
  } catch (const std::exception&) {
    return;  // wrong size or time going backwards: rejected
  }
  have_prev_frame_ = true;
  t_prev_frame_imu_ns_ = t_imu;
  out.verdict = FrontEndVerdict::tracked;
}

}  // namespace vio::firmware
