// The visual-inertial estimator end to end: a vio-sim corridor recording replayed through the real
// pipeline (ReplayImu/ReplayCamera at max speed -> SensorPipeline -> VisualInertialEstimator, with
// PosePublisher propagating every IMU sample), scored against the simulator's ground truth with the
// same alignment and ATE code vio-eval uses, next to the IMU-only estimator on the same bytes.
// VIO_VI_DATASET=DIR runs the same replay on any EuRoC-format dataset and prints the figures.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "vio/drivers/replay/euroc_dataset.hpp"
#include "vio/drivers/replay/replay_camera.hpp"
#include "vio/drivers/replay/replay_clock.hpp"
#include "vio/drivers/replay/replay_imu.hpp"
#include "vio/core/trajectory/alignment.hpp"
#include "vio/core/trajectory/association.hpp"
#include "vio/core/trajectory/trajectory_io.hpp"
#include "vio/core/trajectory/trajectory_metrics.hpp"
#include "vio/firmware/euroc_sensor.hpp"
#include "vio/firmware/inertial_only_estimator.hpp"
#include "vio/firmware/pose_publisher.hpp"
#include "vio/firmware/sensor_pipeline.hpp"
#include "vio/firmware/visual_inertial_estimator.hpp"
#include "vio/rt/clock.hpp"
#include "vio/tools/sim/simulator.hpp"

namespace vio::firmware {
namespace {
namespace fs = std::filesystem;

constexpr std::int64_t kMs = 1'000'000;

struct ReplayResult {
  std::vector<PublishedPose> poses;
  PosePublisherStats publisher;
  SensorPipelineStats pipeline;
  double ate_rmse_m = -1.0;
  double ate_max_m = -1.0;
  double length_m = 0.0;
  std::size_t matched = 0;
};

double status_share(const PosePublisherStats& s, EstimatorStatus st) {
  std::uint64_t total = 0;
  for (std::uint64_t n : s.epochs_by_status) total += n;
  return total == 0 ? 0.0 : static_cast<double>(s.epochs_by_status[static_cast<std::size_t>(st)]) / static_cast<double>(total);
}

ReplayResult replay(const fs::path& dir, SampleSink& estimator, rt::LatestValue<StateSnapshot>& state,
                    const core::ImuNoise& noise) {
  ReplayResult r;
  const auto ds = std::make_shared<const drivers::EurocDataset>(drivers::EurocDataset::open(dir));
  drivers::ReplayClockOptions clock_options;
  clock_options.speed = drivers::ReplayClockOptions::kMaxSpeed;
  clock_options.max_imu_lead_ns = 100 * kMs;
  drivers::ReplayClock clock(clock_options);
  drivers::ReplayImu imu(ds, clock);
  drivers::ReplayCamera camera(ds, clock);
  PosePublisher publisher(state, noise, nullptr, PoseCanConfig{});
  SensorPipelineConfig config;
  config.lossless = true;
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
  r.publisher = publisher.stats();
  r.pipeline = pipeline.stats();

  const fs::path gt_path = dir / "mav0" / "state_groundtruth_estimate0" / "data.csv";
  if (!fs::exists(gt_path)) return r;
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
  if (m.size() < 10) return r;
  const core::Similarity3 T = core::align_trajectories(m, core::AlignmentOptions{});
  const core::AbsoluteErrors e = core::compute_absolute_errors(m, T);
  r.ate_rmse_m = e.translation.rmse;
  r.ate_max_m = e.translation.max;
  r.length_m = core::trajectory_length_m(m.gt);
  return r;
}

void print(const char* what, const ReplayResult& r) {
  std::printf("%s: %zu poses, %zu matched, length %.1f m, ATE rmse %.3f m, max %.3f m; status tracking %.1f %%, "
              "inertial_only %.1f %%, lost %.1f %%\n",
              what, r.poses.size(), r.matched, r.length_m, r.ate_rmse_m, r.ate_max_m,
              100 * status_share(r.publisher, EstimatorStatus::tracking),
              100 * status_share(r.publisher, EstimatorStatus::inertial_only),
              100 * status_share(r.publisher, EstimatorStatus::lost));
}

// T_i_c of cam0 relative to the IMU (EuRoC stores both relative to the body frame B).
core::CameraCalibration cam0_of(const fs::path& dir) {
  EurocCamera cam = load_euroc_camera(dir / "mav0" / "cam0" / "sensor.yaml");
  const EurocImu imu = load_euroc_imu(dir / "mav0" / "imu0" / "sensor.yaml");
  cam.calibration.T_i_c = imu.T_B_i.inverse() * cam.T_B_c;
  return cam.calibration;
}
core::ImuNoise noise_of(const fs::path& dir) { return load_euroc_imu(dir / "mav0" / "imu0" / "sensor.yaml").noise; }

TEST(VisualInertialEstimatorReplay, CorridorBeatsDeadReckoningAndSaysWhatItIs) {
  const fs::path dir = fs::path(::testing::TempDir()) /
                       ("vio_fw_vi_corridor_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()));
  fs::remove_all(dir);
  tools::SimulationConfig c = tools::default_simulation_config();
  c.profile = "corridor";
  c.duration_s = 15.0;
  c.seed = 3;
  {
    tools::Simulator sim(c);
    tools::EurocDatasetSink sink(dir, c);
    (void)sim.run(sink);
  }
  const core::ImuNoise noise = noise_of(dir);
  VisualInertialEstimatorConfig vc;
  vc.static_init.window_s = 0.5;  // the profile rests ~0.9 s once the simulator's guard time is cut off
  rt::LatestValue<StateSnapshot> vi_state;
  VisualInertialEstimator vi(vc, noise, cam0_of(dir), vi_state);
  const ReplayResult v = replay(dir, vi, vi_state, noise);
  print("visual-inertial", v);
  core::StaticInitializerConfig ic;
  ic.window_s = 0.5;
  rt::LatestValue<StateSnapshot> io_state;
  InertialOnlyEstimator io(noise, io_state, ic);
  const ReplayResult d = replay(dir, io, io_state, noise);
  print("IMU only", d);
  const VisualInertialEstimatorCounters vcnt = vi.counters();
  std::printf("frames seen %llu, used %llu, rejected %llu, keyframes %llu, resets %llu\n",
              static_cast<unsigned long long>(vcnt.frames_seen), static_cast<unsigned long long>(vcnt.frames_used),
              static_cast<unsigned long long>(vcnt.frames_rejected), static_cast<unsigned long long>(vcnt.keyframes),
              static_cast<unsigned long long>(vcnt.resets));

  ASSERT_GT(v.matched, 1000U);
  EXPECT_LT(v.ate_rmse_m, 0.5);
  EXPECT_LT(v.ate_rmse_m, 0.3 * d.ate_rmse_m);
  EXPECT_GT(status_share(v.publisher, EstimatorStatus::tracking), 0.5);
  EXPECT_EQ(status_share(v.publisher, EstimatorStatus::lost), 0.0);
  EXPECT_EQ(vcnt.resets, 0U);
  EXPECT_EQ(v.publisher.epochs, v.pipeline.imu_published);  // a pose for every IMU sample
  fs::remove_all(dir);
}

TEST(VisualInertialEstimatorReplay, AnyDatasetFromTheEnvironment) {
  const char* env = std::getenv("VIO_VI_DATASET");
  if (env == nullptr) GTEST_SKIP() << "set VIO_VI_DATASET=DIR to replay an EuRoC-format dataset";
  const fs::path dir(env);
  const core::ImuNoise noise = noise_of(dir);
  VisualInertialEstimatorConfig vc;
  if (const char* s = std::getenv("VIO_VI_NOISE_SCALE")) vc.smoother.imu_noise_scale = std::atof(s);
  rt::LatestValue<StateSnapshot> vi_state;
  VisualInertialEstimator vi(vc, noise, cam0_of(dir), vi_state);
  const ReplayResult v = replay(dir, vi, vi_state, noise);
  print(dir.c_str(), v);
}

}  // namespace
}  // namespace vio::firmware
