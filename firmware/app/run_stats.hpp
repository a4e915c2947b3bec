#pragma once
// The statistics of one run, written as one JSON object (--stats-out) and as a human summary.
// Keys are a contract scripts rely on (see docs/stats.md); a figure not measured is null.
#include <array>
#include <cstdint>
#include <optional>
#include <string>

#include "sensor_recorder.hpp"

#include "vio/firmware/can_inbound_receiver.hpp"
#include "vio/firmware/pose_publisher.hpp"
#include "vio/firmware/sensor_pipeline.hpp"
#include "vio/firmware/smoother_solve_counts.hpp"
#include "vio/rt/latency_histogram.hpp"

namespace vio::firmware {

struct RunStats {
  SensorPipelineStats pipeline;
  rt::LatencyHistogram::Summary frame_processing_ns;
  rt::LatencyHistogram::Summary frame_cpu_ns;
  rt::LatencyHistogram::Summary frontend_ns;  // the front end's part of frame_processing_ns
  rt::LatencyHistogram::Summary frame_handoff_ns;
  rt::LatencyHistogram::Summary imu_to_can_ns;
  PosePublisherStats publisher;
  double init_time_s = -1.0;  // < 0: never initialised
  bool moving_start = false;   // loose-prior start without a still window (VisualInertialEstimator)
  bool dynamic_start = false;  // started from the first frames by structure from motion + alignment
  // Camera-IMU time offset in use at the end (t_imu = t_cam + td): the calibration's, or the online
  // estimate with its standard deviation when estimated (time_offset_sigma_ms < 0: not estimated).
  double time_offset_ms = 0.0;
  double time_offset_sigma_ms = -1.0;
  std::uint64_t time_offset_clamps = 0;  // LM steps that ended at the hard bound on td
  // cam0's extrinsic at the end, when refined online: its correction from the calibration (rotation
  // vector in deg, translation in m, body frame) and their standard deviations.
  bool extrinsic_estimated = false;
  std::array<double, 3> extrinsic_rotation_deg{}, extrinsic_translation_m{};
  std::array<double, 3> extrinsic_rotation_sigma_deg{}, extrinsic_translation_sigma_m{};
  // RMS reprojection error after each solve, px: mean over the used frames, and the last ~5 s.
  double reprojection_rms_px_mean = 0.0;
  double reprojection_rms_px_recent = 0.0;
  SmootherSolveCounts solves;  // how the smoother's solves ended
  // A replay at maximum speed: every hand-off waits for the stage after it, so the IMU -> CAN
  // figures include that queueing and say nothing about real-time latency.
  bool lossless = false;
  std::uint64_t estimator_resets = 0;  // re-initialisations after divergence or a long gap
  // The CAN receive thread's counts (zeros when nothing is received); the command results are the
  // publisher's (PosePublisherStats::commands_*).
  InboundCanStats can_in;
  // Wheel speeds the estimator's smoother took / refused / lost at its hand-over ring.
  std::uint64_t wheel_speeds_used = 0, wheel_speeds_refused = 0, wheel_speeds_dropped = 0;
  double wall_s = 0.0;
  double cpu_total_s = 0.0;
  double peak_rss_mb = 0.0;
  double data_span_s = 0.0;  // dataset time covered by the IMU samples handed on
  std::optional<SensorRecorderStats> recording;  // --record: "recording" in the JSON
};

// The rotation correction over the axes the motion observed (sigma below kObservedAxisSigmaDeg),
// deg: what the online extrinsic says about the calibration. Above kSuspectExtrinsicDeg the summary
// says to recalibrate (a wrong T_i_c is otherwise silent: the reprojection error barely shows it,
// vi_camera_input_faults_test). On the simulated corridor: <= 0.5 deg from the right calibration,
// about 9.4 deg from one 10 deg off. 0 when the extrinsic is not estimated.
inline constexpr double kObservedAxisSigmaDeg = 0.5;
inline constexpr double kSuspectExtrinsicDeg = 2.0;
double observed_extrinsic_rotation_deg(const RunStats& s);

// Fills wall-independent process figures (CPU, peak RSS) from getrusage.
void fill_process_figures(RunStats& s);
std::string to_json(const RunStats& s);
std::string to_summary(const RunStats& s);
// Writes text to path through path + ".tmp" and rename(), so a reader (a script polling the file
// after SIGUSR1) never sees half an object. Returns an empty string or the error.
std::string write_file_atomically(const std::string& path, const std::string& text);

}  // namespace vio::firmware
