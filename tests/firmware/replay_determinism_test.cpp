// A replay at maximum speed is repeatable: the vio-firmware binary run twice on the same vio-sim
// recording (corridor, moving, mono) gives the same trajectory. The front-end thread runs ahead of
// the estimator by a varying number of frames; it takes the gyro bias and td the estimator had a
// fixed number of frames earlier (VisualFrontEndStage::after_result), not its newest, so the KLT
// prior, the tracks and the smoother's input are those of every other run. The smoother's time
// budget (wall time) is lifted: on a loaded machine it would cut iterations where another run did
// not. The publisher's IMU-rate poses between two smoothed frames are propagated from whichever
// state it has when it sends them, so a few of those may differ; the smoothed states may not.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "child_process.hpp"
#include "vio/core/trajectory/alignment.hpp"
#include "vio/core/trajectory/association.hpp"
#include "vio/core/trajectory/trajectory_io.hpp"
#include "vio/core/trajectory/trajectory_metrics.hpp"
#include "vio/tools/sim/simulator.hpp"

namespace vio::firmware {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> lines_of(const fs::path& p) {
  std::vector<std::string> out;
  std::ifstream in(p);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

TEST(ReplayDeterminism, TwoRunsOfOneRecordingGiveTheSameTrajectory) {
#ifdef VIO_CROSSCOMPILING
  GTEST_SKIP() << "cross build: the firmware binary is for the target";
#endif
  vio::test::ScratchDir dir("vio_replay_determinism");
  tools::SimulationConfig c = tools::default_simulation_config();
  c.profile = "corridor";
  c.duration_s = 15.0;
  c.seed = 5;
  for (core::CameraCalibration& cam : c.cameras) cam = tools::downscaled_camera(cam, 2);
  {
    tools::Simulator sim(c);
    tools::EurocDatasetSink sink(dir.path() / "data", c);
    (void)sim.run(sink);
    sink.sync();
  }
  std::ofstream(dir.path() / "cfg.yaml") << "sensors: {camera: {driver: replay}, imu: {driver: replay}}\n"
                                            "estimator: {smoother: {time_budget_ms: 10000}}\n";
  const core::Trajectory gt = core::read_trajectory(dir.path() / "data" / "mav0" / "state_groundtruth_estimate0" / "data.csv");
  double ate_m[2] = {-1.0, -1.0};
  for (int run = 0; run < 2; ++run) {
    const fs::path tum = dir.path() / ("run" + std::to_string(run) + ".tum");
    vio::test::SpawnOptions so;
    so.stderr_file = dir.path() / "err.txt";
    const pid_t pid = vio::test::spawn(VIO_FIRMWARE_BIN,
                                       {"--config", (dir.path() / "cfg.yaml").string(), "--replay",
                                        (dir.path() / "data").string(), "--speed", "max", "--mono", "--trajectory-out",
                                        tum.string(), "--quiet"},
                                       so);
    ASSERT_GT(pid, 0);
    ASSERT_EQ(vio::test::wait_exit(pid, 600'000), 0) << vio::test::read_file(dir.path() / "err.txt");
    const core::Trajectory est = core::read_trajectory(tum);
    const core::MatchedTrajectories m = core::select_matches(gt, est, core::associate(gt, est));
    ASSERT_GT(m.size(), 1000u);
    ate_m[run] = core::compute_absolute_errors(m, core::align_trajectories(m, core::AlignmentOptions{})).translation.rmse;
  }
  const std::vector<std::string> a = lines_of(dir.path() / "run0.tum"), b = lines_of(dir.path() / "run1.tum");
  ASSERT_EQ(a.size(), b.size());
  std::size_t differ = 0;
  for (std::size_t k = 0; k < a.size(); ++k) differ += a[k] != b[k] ? 1 : 0;
  std::printf("two runs: ATE %.9f m and %.9f m; %zu of %zu poses differ\n", ate_m[0], ate_m[1], differ, a.size());
  // Before the fixed lag, runs of one recording differed by millimetres to centimetres of ATE and in
  // nearly every pose after the first frames. Now 10-30 of 2801 poses differ: one to three frame
  // intervals of 10 IMU-rate poses that the publisher propagated from the older state. That moves
  // the ATE by up to about 1e-5 m.
  EXPECT_NEAR(ate_m[0], ate_m[1], 1e-4);
  EXPECT_LT(static_cast<double>(differ), 0.05 * static_cast<double>(a.size()));
}

}  // namespace
}  // namespace vio::firmware
