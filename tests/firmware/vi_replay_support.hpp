#pragma once
// Test support: replay a EuRoC-format dataset through the real pipeline (ReplayImu/ReplayCamera at
// max speed, lossless -> SensorPipeline -> an estimator stage, PosePublisher on every IMU sample) and
// score the published poses against the dataset's ground truth with vio-eval's code (posyaw ATE).
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "vio/core/trajectory/alignment.hpp"
#include "vio/core/trajectory/association.hpp"
#include "vio/core/trajectory/trajectory_io.hpp"
#include "vio/core/trajectory/trajectory_metrics.hpp"
#include "vio/drivers/replay/euroc_dataset.hpp"
#include "vio/drivers/replay/replay_camera.hpp"
#include "vio/drivers/replay/replay_clock.hpp"
#include "vio/drivers/replay/replay_imu.hpp"
#include "vio/firmware/euroc_sensor.hpp"
#include "vio/firmware/pose_publisher.hpp"
#include "vio/firmware/sensor_pipeline.hpp"
#include "vio/firmware/visual_inertial_estimator.hpp"
#include "vio/rt/clock.hpp"
#include "vio/tools/sim/simulator.hpp"

namespace vio::firmware::test {
namespace fs = std::filesystem;

constexpr std::int64_t kMs = 1'000'000;

// Estimator configuration of the replay tests: the smoother's per-update time budget is lifted, so
// a result depends on the data and not on how fast the machine (or a sanitizer build) runs; the
// iteration bound still applies. The budget itself is tested in tests/vio_core.
inline VisualInertialEstimatorConfig replay_test_config() {
  VisualInertialEstimatorConfig vc;
  vc.smoother.time_budget_ms = 1e9;
  return vc;
}

struct ReplayResult {
  std::vector<PublishedPose> poses;
  PosePublisherStats publisher;
  SensorPipelineStats pipeline;
  double ate_rmse_m = -1.0;
  double ate_max_m = -1.0;
  double ate_rotation_rmse_deg = -1.0;  // of the published orientation, after the same alignment
  double length_m = 0.0;
  std::size_t matched = 0;
  std::int64_t t_first_ns = 0;  // first IMU stamp of the dataset (fault ranges count from it)
};

inline double status_share(const PosePublisherStats& s, EstimatorStatus st) {
  std::uint64_t total = 0;
  for (std::uint64_t n : s.epochs_by_status) total += n;
  return total == 0 ? 0.0 : static_cast<double>(s.epochs_by_status[static_cast<std::size_t>(st)]) / static_cast<double>(total);
}

// The published poses (initialising ones left out) against the dataset's ground truth, if it has
// one: ATE after the default alignment into r.
inline void score_against_ground_truth(const fs::path& dir, ReplayResult& r) {
  const fs::path gt_path = dir / "mav0" / "state_groundtruth_estimate0" / "data.csv";
  if (!fs::exists(gt_path)) return;
  const core::Trajectory gt = core::read_trajectory(gt_path);
  core::Trajectory est;
  for (const PublishedPose& q : r.poses) {
    if (q.status == EstimatorStatus::initialising) continue;
    core::StampedPose sp;
    sp.t_ns = q.t_ns;
    sp.position_m = Eigen::Vector3d(q.p_w_m[0], q.p_w_m[1], q.p_w_m[2]);
    sp.orientation = Eigen::Quaterniond(q.q_w_i[3], q.q_w_i[0], q.q_w_i[1], q.q_w_i[2]);
    est.poses.push_back(sp);
  }
  const core::MatchedTrajectories m = core::select_matches(gt, est, core::associate(gt, est));
  r.matched = m.size();
  if (m.size() < 10) return;
  const core::Similarity3 T = core::align_trajectories(m, core::AlignmentOptions{});
  const core::AbsoluteErrors e = core::compute_absolute_errors(m, T);
  r.ate_rmse_m = e.translation.rmse;
  r.ate_max_m = e.translation.max;
  r.ate_rotation_rmse_deg = e.rotation.rmse;
  r.length_m = core::trajectory_length_m(m.gt);
}

inline ReplayResult replay(const fs::path& dir, SampleSink& estimator, rt::LatestValue<StateSnapshot>& state,
                    const core::ImuNoise& noise, bool stereo = false) {
  ReplayResult r;
  const auto ds = std::make_shared<const drivers::EurocDataset>(drivers::EurocDataset::open(dir));
  drivers::ReplayClockOptions clock_options;
  clock_options.speed = drivers::ReplayClockOptions::kMaxSpeed;
  clock_options.max_imu_lead_ns = 100 * kMs;
  drivers::ReplayClock clock(clock_options);
  drivers::ReplayImu imu(ds, clock);
  drivers::ReplayCameraOptions camera_options;
  camera_options.stereo = stereo;
  drivers::ReplayCamera camera(ds, clock, camera_options);
  PosePublisher publisher(state, noise, nullptr, PoseCanConfig{});
  SensorPipelineConfig config;
  config.lossless = true;
  // The visual front end on its own thread, as vio-firmware runs it.
  if (auto* vi = dynamic_cast<VisualInertialEstimator*>(&estimator)) config.frame_stage = &vi->front_end_stage();
  SensorPipeline pipeline(imu, camera, estimator, config, &publisher);
  EXPECT_EQ(pipeline.start(), "");
  const std::int64_t give_up = rt::monotonic_now_ns() + 600'000 * kMs;
  PublishedPose p;
  while (!pipeline.finished() && rt::monotonic_now_ns() < give_up) {
    while (publisher.pop_pose(p)) r.poses.push_back(p);
    rt::sleep_for_ns(kMs);
  }
  EXPECT_TRUE(pipeline.finished()) << "the replay did not reach the end";
  pipeline.stop();
  while (publisher.pop_pose(p)) r.poses.push_back(p);
  r.t_first_ns = ds->imu().empty() ? 0 : ds->imu().front().t_ns;
  r.publisher = publisher.stats();
  r.pipeline = pipeline.stats();

  score_against_ground_truth(dir, r);
  return r;
}

inline void print(const char* what, const ReplayResult& r) {
  std::printf("%s: %zu poses, %zu matched, length %.1f m, ATE rmse %.3f m, max %.3f m; status tracking %.1f %%, "
              "inertial_only %.1f %%, lost %.1f %%\n",
              what, r.poses.size(), r.matched, r.length_m, r.ate_rmse_m, r.ate_max_m,
              100 * status_share(r.publisher, EstimatorStatus::tracking),
              100 * status_share(r.publisher, EstimatorStatus::inertial_only),
              100 * status_share(r.publisher, EstimatorStatus::lost));
}

// T_i_c of cam0 relative to the IMU (EuRoC stores both relative to the body frame B).
inline core::CameraCalibration cam0_of(const fs::path& dir) {
  EurocCamera cam = load_euroc_camera(dir / "mav0" / "cam0" / "sensor.yaml");
  const EurocImu imu = load_euroc_imu(dir / "mav0" / "imu0" / "sensor.yaml");
  cam.calibration.T_i_c = imu.T_B_i.inverse() * cam.T_B_c;
  return cam.calibration;
}
// cam1 likewise (stereo datasets).
inline core::CameraCalibration cam1_of(const fs::path& dir) {
  EurocCamera cam = load_euroc_camera(dir / "mav0" / "cam1" / "sensor.yaml");
  const EurocImu imu = load_euroc_imu(dir / "mav0" / "imu0" / "sensor.yaml");
  cam.calibration.T_i_c = imu.T_B_i.inverse() * cam.T_B_c;
  return cam.calibration;
}
inline core::ImuNoise noise_of(const fs::path& dir) { return load_euroc_imu(dir / "mav0" / "imu0" / "sensor.yaml").noise; }


// A vio-sim recording in the test's temp folder (removed by the caller).
inline fs::path simulate(const std::string& name, const tools::SimulationConfig& c) {
  const fs::path dir = fs::path(::testing::TempDir()) /
                       (name + "_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()));
  fs::remove_all(dir);
  tools::Simulator sim(c);
  tools::EurocDatasetSink sink(dir, c);
  (void)sim.run(sink);
  return dir;
}

}  // namespace vio::firmware::test
