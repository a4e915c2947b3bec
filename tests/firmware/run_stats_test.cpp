// The statistics vio-firmware writes (--stats-out JSON, the summary it prints): every key scripts
// rely on (issue 5's list), how the estimator started, and the IMU -> CAN figure labelled for what
// it is in a lossless replay (queueing, not real-time latency).
#include "run_stats.hpp"

#include <gtest/gtest.h>

#include <string>

namespace vio::firmware {
namespace {

TEST(RunStats, JsonHasEveryKeyScriptsRelyOn) {
  RunStats s;
  s.init_time_s = 1.25;
  const std::string json = to_json(s);
  for (const char* key : {"frames_in", "frames_processed", "frames_dropped", "imu_in", "imu_dropped", "poses_out",
                          "pose_rate_hz", "can_frames_out", "can_frames_failed", "latency_imu_to_can_us",
                          "frame_processing_ms", "frame_cpu_ms", "cpu_s", "wall_s", "peak_rss_mb", "init_time_s", "reset_count",
                          "status_share", "init_mode", "time_offset_ms", "time_offset_sigma_ms", "time_offset_clamps", "extrinsic_correction",
                          "reprojection_rms_px", "smoother_solves"}) {
    EXPECT_NE(json.find(std::string("\"") + key + "\":"), std::string::npos) << key << " missing in\n" << json;
  }
  EXPECT_NE(json.find("\"init_mode\": \"static\""), std::string::npos) << json;
}

TEST(RunStats, SmootherSolvesSayHowTheSolvesEnded) {
  RunStats s;
  EXPECT_NE(to_json(s).find("\"smoother_solves\": {\"count\": 0, \"iterations_mean\": null,"), std::string::npos)
      << to_json(s);
  s.solves = {4, 18, 1, 2, 1, 0};
  EXPECT_NE(to_json(s).find("\"smoother_solves\": {\"count\": 4, \"iterations_mean\": 4.5, \"converged\": 1, "
                            "\"iteration_limit\": 2, \"time_budget\": 1, \"no_descent\": 0}"),
            std::string::npos)
      << to_json(s);
  EXPECT_NE(to_summary(s).find("solves: 4, 4.5 iterations each on average; 25.0 % converged, 50.0 % at the iteration cap, "
                               "25.0 % at the time budget, 0.0 % without descent"),
            std::string::npos)
      << to_summary(s);
}

TEST(RunStats, InitModeSaysHowTheEstimatorStarted) {
  RunStats s;
  EXPECT_NE(to_json(s).find("\"init_mode\": \"none\""), std::string::npos);
  EXPECT_NE(to_summary(s).find("init:   never"), std::string::npos);
  s.init_time_s = 3.0;
  s.moving_start = true;
  EXPECT_NE(to_json(s).find("\"init_mode\": \"moving\""), std::string::npos);
  EXPECT_NE(to_summary(s).find("(moving start)"), std::string::npos) << to_summary(s);
  s.moving_start = false;
  s.dynamic_start = true;
  EXPECT_NE(to_json(s).find("\"init_mode\": \"dynamic\""), std::string::npos);
  EXPECT_NE(to_summary(s).find("(dynamic start: structure from motion + alignment)"), std::string::npos) << to_summary(s);
}

TEST(RunStats, TimeOffsetSaysWhetherItWasEstimated) {
  RunStats s;
  s.time_offset_ms = 2.5;
  EXPECT_NE(to_json(s).find("\"time_offset_sigma_ms\": null"), std::string::npos) << to_json(s);
  EXPECT_NE(to_summary(s).find("td:     2.5 ms camera -> IMU (calibration)"), std::string::npos) << to_summary(s);
  s.time_offset_ms = -16.9;
  s.time_offset_sigma_ms = 2.2;
  EXPECT_NE(to_json(s).find("\"time_offset_ms\": -16.9"), std::string::npos) << to_json(s);
  EXPECT_NE(to_json(s).find("\"time_offset_sigma_ms\": 2.2"), std::string::npos) << to_json(s);
  EXPECT_NE(to_summary(s).find("(online estimate, sigma 2.2 ms)"), std::string::npos) << to_summary(s);
}

TEST(RunStats, ExtrinsicCorrectionIsNullUnlessEstimated) {
  RunStats s;
  EXPECT_NE(to_json(s).find("\"extrinsic_correction\": null"), std::string::npos) << to_json(s);
  EXPECT_EQ(to_summary(s).find("T_i_c:"), std::string::npos) << to_summary(s);
  s.extrinsic_estimated = true;
  s.extrinsic_rotation_deg = {0.0, 3.0, 4.0};
  s.extrinsic_translation_m = {0.01, 0.0, 0.0};
  s.extrinsic_rotation_sigma_deg = {0.25, 0.25, 1.0};
  s.extrinsic_translation_sigma_m = {0.02, 0.02, 0.02};
  const std::string json = to_json(s);
  EXPECT_NE(json.find("\"extrinsic_correction\": {\"rotation_deg\": [0, 3, 4], \"translation_m\": [0.01, 0, 0], "
                      "\"rotation_sigma_deg\": [0.25, 0.25, 1], \"translation_sigma_m\": [0.02, 0.02, 0.02], "),
            std::string::npos)
      << json;
  EXPECT_NE(to_summary(s).find("T_i_c:  online estimate, turned 5 deg"), std::string::npos) << to_summary(s);
  EXPECT_NE(to_summary(s).find("moved 1 cm"), std::string::npos) << to_summary(s);
  // Only the axes with sigma < 0.5 deg count as observed: 3 deg about y; below the 2 deg alarm
  // only once that axis is not observed either.
  EXPECT_DOUBLE_EQ(observed_extrinsic_rotation_deg(s), 3.0);
  EXPECT_NE(json.find("\"observed_rotation_deg\": 3}"), std::string::npos) << json;
  EXPECT_NE(to_summary(s).find("off by about 3 deg about the axes the motion observed: recalibrate"), std::string::npos)
      << to_summary(s);
  s.extrinsic_rotation_sigma_deg = {0.25, 0.8, 1.0};
  EXPECT_DOUBLE_EQ(observed_extrinsic_rotation_deg(s), 0.0);
  EXPECT_EQ(to_summary(s).find("recalibrate"), std::string::npos) << to_summary(s);
}

TEST(RunStats, LosslessReplayDoesNotCallQueueingLatency) {
  RunStats s;
  s.imu_to_can_ns.count = 10;
  s.imu_to_can_ns.p50 = 50'000;
  EXPECT_NE(to_summary(s).find("latency IMU sample -> CAN send: p50 50"), std::string::npos) << to_summary(s);
  s.lossless = true;
  const std::string text = to_summary(s);
  EXPECT_EQ(text.find("latency IMU sample"), std::string::npos) << text;
  EXPECT_NE(text.find("not a real-time latency"), std::string::npos) << text;
}

}  // namespace
}  // namespace vio::firmware
