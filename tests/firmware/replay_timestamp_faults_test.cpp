// Fault matrix, IMU timestamps (issue 7): a vio-sim recording with duplicated, out-of-order and
// jumping IMU stamps, replayed through the real pipeline (ReplayImu/ReplayCamera at max speed ->
// SensorPipeline -> InertialOnlyEstimator, PosePublisher -> FakeCanBus). The reader refuses the
// recording by default; with EurocBadTimestamp::skip the replay runs to the end without a hang,
// publishes a pose for every accepted IMU sample (never more than one skipped sample apart), and
// every counter agrees with the faults the simulator injected.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "vio/drivers/fake_can_bus.hpp"
#include "vio/drivers/replay/euroc_dataset.hpp"
#include "vio/drivers/replay/euroc_format_error.hpp"
#include "vio/drivers/replay/replay_camera.hpp"
#include "vio/drivers/replay/replay_clock.hpp"
#include "vio/drivers/replay/replay_imu.hpp"
#include "vio/firmware/inertial_only_estimator.hpp"
#include "vio/firmware/pose_publisher.hpp"
#include "vio/firmware/sensor_pipeline.hpp"
#include "vio/rt/clock.hpp"
#include "vio/tools/sim/simulator.hpp"

namespace vio::firmware {
namespace {
namespace fs = std::filesystem;

constexpr std::int64_t kMs = 1'000'000;

// 6 s of the corridor profile (it starts at rest, for the static initialisation), a 188 x 120 camera
// at 5 Hz without blur: the IMU path is under test, rendering only has to feed the camera thread.
tools::SimulationConfig faulty_sim(const std::string& faults) {
  tools::SimulationConfig c = tools::default_simulation_config();
  c.profile = "corridor";
  c.duration_s = 6.0;
  c.seed = 21;
  c.camera_rate_hz = 5.0;
  c.photometric.blur_max_subframes = 1;
  for (core::CameraCalibration& cam : c.cameras) cam = tools::downscaled_camera(cam, 4);
  c.faults = tools::parse_fault_spec(faults);
  return c;
}

TEST(ReplayTimestampFaults, PipelineKeepsPublishingAtImuRateAndCountersTellTheTruth) {
  const fs::path dir = fs::path(::testing::TempDir()) /
                       ("vio_fw_ts_faults_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()));
  fs::remove_all(dir);
  const tools::SimulationConfig sim_config = faulty_sim("dup_ts=0.02,ooo_ts=0.02,jump_ts=0.01");
  tools::SimulationStats injected;
  std::int64_t imu_period_ns = 0;
  {
    tools::Simulator sim(sim_config);
    imu_period_ns = sim.imu_period_ns();
    tools::EurocDatasetSink sink(dir, sim_config);
    injected = sim.run(sink);
  }
  ASSERT_GE(injected.imu_dup_ts, 3U);
  ASSERT_GE(injected.imu_ooo_ts, 3U);
  ASSERT_GE(injected.imu_jump_ts, 2U);
  const std::uint64_t n_injected = injected.imu_dup_ts + injected.imu_ooo_ts + injected.imu_jump_ts;

  // Default: the recording is refused with the file and line of the first bad row.
  try {
    (void)drivers::EurocDataset::open(dir);
    FAIL() << "a recording with bad IMU stamps must be refused by default";
  } catch (const drivers::EurocFormatError& e) {
    EXPECT_NE(std::string(e.what()).find("imu0/data.csv:"), std::string::npos) << e.what();
  }
  drivers::EurocDatasetOptions skip;
  skip.csv.on_bad_timestamp = drivers::EurocBadTimestamp::skip;
  const auto ds = std::make_shared<const drivers::EurocDataset>(drivers::EurocDataset::open(dir, skip));
  ASSERT_EQ(ds->imu().size(), injected.imu_rows - n_injected);

  drivers::ReplayClockOptions clock_options;
  clock_options.speed = drivers::ReplayClockOptions::kMaxSpeed;
  clock_options.max_imu_lead_ns = 100 * kMs;
  drivers::ReplayClock clock(clock_options);
  drivers::ReplayImu imu(ds, clock);
  drivers::ReplayCamera camera(ds, clock);
  drivers::FakeCanBus bus(clock, 16384);  // holds every frame of the run (5.5 per epoch)

  core::ImuNoise noise = sim_config.imu;
  rt::LatestValue<StateSnapshot> state;
  core::StaticInitializerConfig init;
  init.window_s = 0.5;  // the profile rests ~0.9 s once the simulator's guard time is cut off
  InertialOnlyEstimator estimator(noise, state, init);
  PosePublisher publisher(state, noise, &bus, PoseCanConfig{});
  SensorPipelineConfig config;
  config.lossless = true;  // max speed: nothing may be lost
  SensorPipeline pipeline(imu, camera, estimator, config, &publisher);

  ASSERT_EQ(pipeline.start(), "");
  std::vector<PublishedPose> poses;
  const std::int64_t give_up = rt::monotonic_now_ns() + 60'000 * kMs;
  PublishedPose p;
  while (!pipeline.finished() && rt::monotonic_now_ns() < give_up) {
    while (publisher.pop_pose(p)) poses.push_back(p);
    rt::sleep_for_ns(kMs);
  }
  const bool finished = pipeline.finished();
  pipeline.stop();
  while (publisher.pop_pose(p)) poses.push_back(p);
  ASSERT_TRUE(finished) << "the replay did not reach the end within 60 s";

  // The driver: every skipped row counted, nothing lost.
  const hal::ImuStats is = imu.stats();
  EXPECT_EQ(is.rejected, n_injected);
  EXPECT_EQ(is.samples, ds->imu().size());
  EXPECT_EQ(is.dropped, 0U);

  // The pipeline: every accepted sample in order to the estimator and the publisher.
  const SensorPipelineStats ps = pipeline.stats();
  EXPECT_EQ(ps.imu_in, ds->imu().size());
  EXPECT_EQ(ps.imu_processed, ds->imu().size());
  EXPECT_EQ(ps.imu_published, ds->imu().size());
  EXPECT_EQ(ps.imu_dropped, 0U);
  EXPECT_EQ(ps.out_of_order, 0U);
  EXPECT_EQ(ps.frames_processed, ds->cam0().frames().size());
  EXPECT_EQ(estimator.frames_seen(), ds->cam0().frames().size());

  // The publisher: one epoch per sample; IMU-only is what it says, never tracking or lost.
  const PosePublisherStats pub = publisher.stats();
  EXPECT_EQ(pub.epochs, ds->imu().size());
  const auto status = [&](EstimatorStatus s) { return pub.epochs_by_status[static_cast<std::size_t>(s)]; };
  EXPECT_EQ(status(EstimatorStatus::tracking), 0U);
  EXPECT_EQ(status(EstimatorStatus::lost), 0U);
  EXPECT_EQ(status(EstimatorStatus::initialising) + status(EstimatorStatus::inertial_only), pub.epochs);
  ASSERT_GE(estimator.init_time_s(), 0.0) << "static initialisation on the resting start";
  EXPECT_LT(estimator.init_time_s(), 0.9);
  EXPECT_EQ(pub.poses, status(EstimatorStatus::inertial_only));
  EXPECT_EQ(pub.poses_not_queued, 0U);
  EXPECT_EQ(pub.state_resets, 0U);

  // CAN: every epoch's frames reached the bus; nothing refused.
  EXPECT_EQ(pub.can_frames_failed, 0U);
  EXPECT_EQ(bus.stats().tx_frames, pub.can_frames_out);
  EXPECT_EQ(bus.sent_pending(), pub.can_frames_out);
  EXPECT_GE(pub.can_frames_out, 5 * pub.epochs);

  // Poses at IMU rate from initialisation to the end: one per accepted sample, at its time, so one
  // period apart except where the reader skipped a row (its instant is missing: two periods; the
  // faults are isolated, so never more).
  ASSERT_EQ(poses.size(), pub.poses);
  // The publisher may run ahead of the estimator thread, so the first pose comes a little after the
  // estimator's initial state (~0.5 s of 5.8 s); half the run is a bound a loaded machine still meets.
  ASSERT_GT(poses.size(), ds->imu().size() / 2);
  const std::size_t first = ds->imu().size() - poses.size();  // samples before the initial state
  std::size_t mismatched = 0, one = 0, two = 0, other = 0;
  for (std::size_t k = 0; k < poses.size(); ++k) {
    if (poses[k].t_ns != ds->imu()[first + k].t_ns) ++mismatched;
    if (k == 0) continue;
    const std::int64_t dt = poses[k].t_ns - poses[k - 1].t_ns;
    if (dt == imu_period_ns) ++one;
    else if (dt == 2 * imu_period_ns) ++two;
    else ++other;
  }
  EXPECT_EQ(mismatched, 0U) << "a pose for every accepted sample from initialisation to the last";
  EXPECT_EQ(other, 0U) << "a pose gap other than one or two IMU periods";
  std::size_t dataset_gaps = 0;
  for (std::size_t k = 1; k < ds->imu().size(); ++k) {
    if (ds->imu()[k].t_ns - ds->imu()[k - 1].t_ns == 2 * imu_period_ns) ++dataset_gaps;
  }
  EXPECT_EQ(dataset_gaps, n_injected) << "each skipped row leaves exactly its own instant out";
  EXPECT_GE(two, 1U) << "skipped rows after initialisation show as gaps";
  EXPECT_LE(two, n_injected);
  std::printf("injected dup %zu ooo %zu jump %zu; replayed %zu samples, %zu poses (%zu two-period gaps), %llu CAN frames\n",
              injected.imu_dup_ts, injected.imu_ooo_ts, injected.imu_jump_ts, ds->imu().size(), poses.size(), two,
              static_cast<unsigned long long>(pub.can_frames_out));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace vio::firmware
