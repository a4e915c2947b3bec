// Wheel odometry end to end: vio-sim's wheeled robot with its VIO_WheelSpeed log (vio-sim
// --wheel-can-log, on the dataset's clock), replayed by the vio-firmware binary with --can-in: the
// CAN receive thread decodes the frames and hands them to the estimator, whose smoother takes them
// as its wheel-speed factor (estimator.smoother.wheel_speed). The same monocular recording is
// replayed without and with the factor; a log with a wheel-size error (speeds x 1.25) then drags the
// trajectory's scale along, which only an acting factor can do.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "child_process.hpp"
#include "vio/core/trajectory/alignment.hpp"
#include "vio/core/trajectory/association.hpp"
#include "vio/core/trajectory/trajectory_io.hpp"
#include "vio/core/trajectory/trajectory_metrics.hpp"
#include "vio/tools/sim/simulator.hpp"
#include "vio/tools/sim/wheel_odometry.hpp"

namespace vio::firmware {
namespace {

namespace fs = std::filesystem;

struct ReplayRun {
  double ate_m = -1.0;
  double length_ratio = 0.0;  // estimated / true path length over the matched poses
  double used = -1.0, received = -1.0, resets = -1.0;
};

class WheelSpeedReplay : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::path(::testing::TempDir()) /
                        ("vio_wheel_replay_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed())));
    fs::remove_all(*dir_);
    fs::create_directories(*dir_);
    tools::SimulationConfig c = tools::default_simulation_config();
    c.profile = "corridor";
    c.duration_s = 30.0;
    c.seed = 1;
    for (core::CameraCalibration& cam : c.cameras) cam = tools::downscaled_camera(cam, 2);
    tools::Simulator sim(c);
    tools::EurocDatasetSink sink(*dir_ / "data", c);
    (void)sim.run(sink);
    sink.sync();
    tools::WheelOdometryConfig w;  // 50 Hz, 0.01 m/s noise, body z forward, the IMU on the axle
    tools::write_wheel_speed_candump(*dir_ / "wheel.log", sim.wheel_odometry(w), w);
    w.scale = 1.25;
    tools::write_wheel_speed_candump(*dir_ / "wheel-x1.25.log", sim.wheel_odometry(w), w);
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
  }

  static ReplayRun replay(const std::string& name, bool wheel, const std::string& log) {
    const fs::path cfg = *dir_ / (name + ".yaml"), tum = *dir_ / (name + ".tum"), stats = *dir_ / (name + ".json");
    std::ofstream(cfg) << "sensors: {camera: {driver: replay}, imu: {driver: replay}}\n"
                          "can: {wheel_speed: true}\n"
                          // vio-sim's robots: body z forward, body x up.
                          "estimator: {smoother: {non_holonomic: {forward_axis: [0, 0, 1], up_axis: [1, 0, 0]}, "
                          "wheel_speed: {enabled: "
                       << (wheel ? "true" : "false") << ", sigma_mps: 0.02}}}\n";
    vio::test::SpawnOptions so;
    so.stderr_file = *dir_ / (name + ".err");
    const pid_t pid = vio::test::spawn(VIO_FIRMWARE_BIN,
                                       {"--config", cfg.string(), "--replay", (*dir_ / "data").string(), "--speed", "max",
                                        "--can-in", (*dir_ / log).string(), "--trajectory-out", tum.string(),
                                        "--stats-out", stats.string(), "--quiet"},
                                       so);
    ReplayRun r;
    if (pid <= 0) return r;
    if (vio::test::wait_exit(pid, 600'000) != 0) {
      ADD_FAILURE() << name << ": " << vio::test::read_file(*dir_ / (name + ".err"));
      return r;
    }
    const std::string json = vio::test::read_file(stats);
    const auto wheel_at = json.find("\"wheel_speed\"");
    if (wheel_at != std::string::npos) {
      const std::string w = json.substr(wheel_at, json.find('}', wheel_at) - wheel_at);
      r.used = vio::test::json_number(w, "used");
      r.received = vio::test::json_number(w, "received");
    }
    r.resets = vio::test::json_number(json, "reset_count");
    const core::Trajectory gt = core::read_trajectory(*dir_ / "data" / "mav0" / "state_groundtruth_estimate0" / "data.csv");
    const core::Trajectory est = core::read_trajectory(tum);
    const core::MatchedTrajectories m = core::select_matches(gt, est, core::associate(gt, est));
    if (m.size() < 100) return r;
    const core::Similarity3 T = core::align_trajectories(m, core::AlignmentOptions{});
    r.ate_m = core::compute_absolute_errors(m, T).translation.rmse;
    r.length_ratio = core::trajectory_length_m(m.est) / core::trajectory_length_m(m.gt);
    std::printf("%-28s ATE %.3f m, length est/gt %.3f, wheel speeds %g received, %g used, resets %g\n", name.c_str(),
                r.ate_m, r.length_ratio, r.received, r.used, r.resets);
    return r;
  }
  static fs::path* dir_;
};
fs::path* WheelSpeedReplay::dir_ = nullptr;

TEST_F(WheelSpeedReplay, WheelSpeedFromCanReachesTheSmootherAndHoldsTheScale) {
#ifdef VIO_CROSSCOMPILING
  GTEST_SKIP() << "cross build: the firmware binary is for the target";
#endif
  const ReplayRun none = replay("without", false, "wheel.log");
  const ReplayRun with = replay("with", true, "wheel.log");
  ASSERT_GT(none.ate_m, 0.0);
  ASSERT_GT(with.ate_m, 0.0);
  // Every frame of the log was received, and only the configured run used them, all of them.
  EXPECT_GT(with.received, 1400.0);  // 50 Hz over ~30 s
  EXPECT_EQ(with.used, with.received);
  EXPECT_EQ(none.used, 0.0);
  EXPECT_EQ(none.received, with.received);
  EXPECT_EQ(with.resets, 0.0);
  // Measured in four runs (the replay's thread timing varies the tracks): without 0.24-0.47 m ATE,
  // path length 4.6-8.4 % long (monocular scale on a drive at nearly constant speed); with the
  // wheels 0.07-0.12 m, 0.6-1.3 % long.
  EXPECT_LT(with.ate_m, 0.8 * none.ate_m);
  EXPECT_NEAR(with.length_ratio, 1.0, 0.03);
  // A wheel-size error the configuration does not know (speeds x 1.25, scale 1.0): the trajectory
  // stretches with it (1.250-1.255 measured).
  const ReplayRun wrong = replay("wheel scale error x1.25", true, "wheel-x1.25.log");
  EXPECT_GT(wrong.length_ratio, 1.15);
}

}  // namespace
}  // namespace vio::firmware
