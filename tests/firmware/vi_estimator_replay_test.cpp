// The visual-inertial estimator end to end: a vio-sim corridor recording replayed through the real
// pipeline (ReplayImu/ReplayCamera at max speed -> SensorPipeline -> VisualInertialEstimator, with
// PosePublisher propagating every IMU sample), scored against the simulator's ground truth with the
// same alignment and ATE code vio-eval uses, next to the IMU-only estimator on the same bytes.
// VIO_VI_DATASET=DIR runs the same replay on any EuRoC-format dataset and prints the figures.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "vi_replay_support.hpp"
#include "vio/firmware/inertial_only_estimator.hpp"
#include "vio/firmware/visual_inertial_estimator.hpp"

namespace vio::firmware {
namespace {
using namespace test;

// The corridor profile (a wheeled robot) for duration_s, and the estimator for it: the profile rests
// ~0.9 s once the simulator's guard time is cut off, so the static start gets a 0.5 s window.
tools::SimulationConfig corridor(double duration_s, unsigned seed, bool stereo = false) {
  tools::SimulationConfig c = tools::default_simulation_config();
  c.profile = "corridor";
  c.duration_s = duration_s;
  c.seed = seed;
  c.stereo = stereo;
  return c;
}

VisualInertialEstimatorConfig corridor_vi_config() {
  VisualInertialEstimatorConfig vc = replay_test_config();
  vc.static_init.window_s = 0.5;
  return vc;
}

TEST(VisualInertialEstimatorReplay, CorridorBeatsDeadReckoningAndSaysWhatItIs) {
  const fs::path dir = simulate("vio_fw_vi_corridor", corridor(15.0, 3));
  const core::ImuNoise noise = noise_of(dir);
  const VisualInertialEstimatorConfig vc = corridor_vi_config();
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

// A wheeled robot's non-holonomic constraint (SmootherConfig::non_holonomic): the corridor profile
// is a unicycle whose IMU sits on the turning axis (body z forward, x up), so its lateral and
// vertical velocity are zero; the same recording with and without the factor.
TEST(VisualInertialEstimatorReplay, NonHolonomicConstraintOnAWheeledRobot) {
  const fs::path dir = simulate("vio_fw_vi_nhc", corridor(30.0, 4));
  const core::ImuNoise noise = noise_of(dir);
  VisualInertialEstimatorConfig vc = corridor_vi_config();
  rt::LatestValue<StateSnapshot> free_state;
  VisualInertialEstimator free_vi(vc, noise, cam0_of(dir), free_state);
  const ReplayResult f = replay(dir, free_vi, free_state, noise);
  print("without the constraint", f);
  vc.smoother.non_holonomic.enabled = true;
  vc.smoother.non_holonomic.forward_i = Eigen::Vector3d::UnitZ();
  vc.smoother.non_holonomic.up_i = Eigen::Vector3d::UnitX();
  rt::LatestValue<StateSnapshot> nhc_state;
  VisualInertialEstimator nhc_vi(vc, noise, cam0_of(dir), nhc_state);
  const ReplayResult n = replay(dir, nhc_vi, nhc_state, noise);
  print("non-holonomic", n);
  // Sideways and vertical speed of the published trajectory (the truth: 0), from its displacement
  // over 0.1 s (20 poses) in the body frame of the middle pose, while tracking.
  const auto side_speed_rms = [](const ReplayResult& r) {
    double sum = 0.0;
    std::size_t count = 0;
    for (std::size_t k = 10; k + 10 < r.poses.size(); k += 10) {
      const PublishedPose& a = r.poses[k - 10];
      const PublishedPose& m = r.poses[k];
      const PublishedPose& b = r.poses[k + 10];
      if (a.status != EstimatorStatus::tracking || b.status != EstimatorStatus::tracking) continue;
      const double dt = static_cast<double>(b.t_ns - a.t_ns) * 1e-9;
      const Eigen::Vector3d v_w = (Eigen::Vector3d(b.p_w_m[0], b.p_w_m[1], b.p_w_m[2]) -
                                   Eigen::Vector3d(a.p_w_m[0], a.p_w_m[1], a.p_w_m[2])) / dt;
      const Eigen::Quaterniond q(m.q_w_i[3], m.q_w_i[0], m.q_w_i[1], m.q_w_i[2]);
      const Eigen::Vector3d v_i = q.conjugate() * v_w;
      sum += v_i.x() * v_i.x() + v_i.y() * v_i.y();  // body x up, y right
      ++count;
    }
    return count > 0 ? std::sqrt(sum / static_cast<double>(count)) : -1.0;
  };
  const double side_free = side_speed_rms(f), side_nhc = side_speed_rms(n);
  std::printf("ATE %.3f m without, %.3f m with; sideways+vertical speed rms %.4f m/s without, %.4f m/s with\n",
              f.ate_rmse_m, n.ate_rmse_m, side_free, side_nhc);
  ASSERT_GT(n.matched, 1000U);
  EXPECT_EQ(n.publisher.epochs, n.pipeline.imu_published);
  EXPECT_EQ(status_share(n.publisher, EstimatorStatus::lost), 0.0);
  EXPECT_EQ(nhc_vi.counters().resets, 0U);
  // Measured in six runs: ATE 0.082-0.162 m without (median 0.140), 0.107-0.138 m with (median
  // 0.126), sideways speed 3.3-3.5 mm/s either way; with the axes swapped 2.02 m. The replay's own spread (the front end's gyro prior reads
  // the estimator's bias as it comes, so thread timing changes the tracks) is larger than any gain:
  // none is claimed here (vision already holds the velocity's direction; what drifts is the scale
  // along the drive, which only a wheel speed would fix). Asserted: the factor does no harm, and it
  // is active and oriented: the same factor told that "up" is the robot's forward axis (so the
  // forward speed must be zero) ruins the estimate.
  EXPECT_GT(side_nhc, 0.0);
  EXPECT_LT(n.ate_rmse_m, 2.0 * f.ate_rmse_m + 0.02);
  vc.smoother.non_holonomic.forward_i = Eigen::Vector3d::UnitX();
  vc.smoother.non_holonomic.up_i = Eigen::Vector3d::UnitZ();
  rt::LatestValue<StateSnapshot> wrong_state;
  VisualInertialEstimator wrong_vi(vc, noise, cam0_of(dir), wrong_state);
  const ReplayResult w = replay(dir, wrong_vi, wrong_state, noise);
  print("non-holonomic with the axes swapped", w);
  EXPECT_TRUE(w.ate_rmse_m > 3.0 * n.ate_rmse_m || wrong_vi.counters().resets > 0)
      << "ATE " << w.ate_rmse_m << " m with the axes swapped, " << n.ate_rmse_m << " m right";
  fs::remove_all(dir);
}

// Stereo: the replay camera delivers cam0 + cam1 in one frame (FrameInfo::views = 2), as a stereo
// module on one V4L2 device does; the baseline fixes the scale that a straight, steady drive leaves
// weakly observable to a monocular estimator.
TEST(VisualInertialEstimatorReplay, StereoCorridor) {
  const fs::path dir = simulate("vio_fw_vi_stereo_corridor", corridor(15.0, 1, true));
  const core::ImuNoise noise = noise_of(dir);
  const VisualInertialEstimatorConfig vc = corridor_vi_config();
  const core::CameraCalibration cam1 = cam1_of(dir);
  rt::LatestValue<StateSnapshot> s_state;
  VisualInertialEstimator stereo(vc, noise, cam0_of(dir), s_state, &cam1);
  const ReplayResult s = replay(dir, stereo, s_state, noise, true);
  print("stereo", s);
  rt::LatestValue<StateSnapshot> m_state;
  VisualInertialEstimator mono(vc, noise, cam0_of(dir), m_state);
  const ReplayResult m = replay(dir, mono, m_state, noise, false);
  print("mono, same recording", m);
  ASSERT_GT(s.matched, 1000U);
  EXPECT_LT(s.ate_rmse_m, 0.15);
  EXPECT_GT(status_share(s.publisher, EstimatorStatus::tracking), 0.8);
  EXPECT_EQ(stereo.counters().resets, 0U);
  EXPECT_EQ(stereo.counters().frames_rejected, mono.counters().frames_rejected);
  fs::remove_all(dir);
}

// No still window: EuRoC V1_02's real flight from 20 s on (the MAV is airborne), rendered by vio-sim.
fs::path simulate_v102_from_20s(const char* name, const Eigen::Vector3d& gyro_bias_rps = Eigen::Vector3d::Zero()) {
  const fs::path source = fs::path(VIO_SHARED_DATA_DIR) / "groundtruth" / "euroc" / "V1_02_medium.txt";
  if (!fs::exists(source)) return {};
  const fs::path cut = fs::path(::testing::TempDir()) / "vio_fw_v102_from_20s.txt";
  {
    std::ifstream in(source);
    std::ofstream out(cut);
    std::string line;
    double t_first = -1.0;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      const double t = std::stod(line.substr(0, line.find(' ')));
      if (t_first < 0.0) t_first = t;
      if (t >= t_first + 20.0) out << line << '\n';
    }
  }
  tools::SimulationConfig c = tools::default_simulation_config();
  c.trajectory = cut;
  c.duration_s = 15.0;
  c.seed = 2;
  c.initial_gyro_bias_rps = gyro_bias_rps;
  return simulate(name, c);
}

// The dynamic start: structure from motion on the first frames, scale, gravity and velocity by
// alignment (VisualInertialInitializer), well before the loose-prior fallback's 3 s.
TEST(VisualInertialEstimatorReplay, StartsWhileMovingFromTheFirstFrames) {
  const fs::path dir = simulate_v102_from_20s("vio_fw_vi_dynamic_start");
  if (dir.empty()) GTEST_SKIP() << "V1_02_medium.txt is not here (the project's reference data)";
  const core::ImuNoise noise = noise_of(dir);
  VisualInertialEstimatorConfig vc = replay_test_config();
  rt::LatestValue<StateSnapshot> state;
  VisualInertialEstimator vi(vc, noise, cam0_of(dir), state);
  const ReplayResult v = replay(dir, vi, state, noise);
  print("dynamic start (V1_02 from 20 s)", v);
  const VisualInertialEstimatorCounters k = vi.counters();
  std::printf("init after %.2f s, dynamic starts %llu (attempts %llu), moving starts %llu, resets %llu\n",
              vi.init_time_s(), static_cast<unsigned long long>(k.dynamic_starts),
              static_cast<unsigned long long>(k.dynamic_init_attempts), static_cast<unsigned long long>(k.moving_starts),
              static_cast<unsigned long long>(k.resets));
  EXPECT_EQ(k.dynamic_starts, 1U);
  EXPECT_EQ(k.moving_starts, 0U);
  // The first attempt: 1.5 s of frames 0.2 s apart (measured: 1.60 s, ATE 0.016 m, where the
  // loose-prior start below waits 3 s and scores 0.19 m on the same recording).
  EXPECT_LT(vi.init_time_s(), 2.0);
  EXPECT_LT(v.ate_rmse_m, 0.1);
  EXPECT_GT(status_share(v.publisher, EstimatorStatus::tracking), 0.5);
  EXPECT_EQ(k.resets, 0U);
  fs::remove_all(dir);
}

// The same moving start with the gyro bias of the real V1_02 recording's IMU (its ground truth's
// b_w, about 0.08 rad/s): 7 deg over the initialisation window if the start assumed a zero bias.
// The initializer measures it against the images; the same replay with a zero-bias start is the
// baseline (measured, 3 runs: ATE 0.078-0.085 m with a zero start, 0.027-0.028 m estimated; 0.015-0.017 m
// on the same recording without the bias, the test above).
TEST(VisualInertialEstimatorReplay, StartsWhileMovingWithEurocsGyroBias) {
  const Eigen::Vector3d bg(-0.0023, 0.0249, 0.0817);
  const fs::path dir = simulate_v102_from_20s("vio_fw_vi_dynamic_start_bias", bg);
  if (dir.empty()) GTEST_SKIP() << "V1_02_medium.txt is not here (the project's reference data)";
  const core::ImuNoise noise = noise_of(dir);
  double ate_m[2] = {0.0, 0.0};
  for (const bool estimate : {false, true}) {
    SCOPED_TRACE(estimate);
    VisualInertialEstimatorConfig vc = replay_test_config();
    vc.dynamic_init_config.estimate_gyro_bias = estimate;
    rt::LatestValue<StateSnapshot> state;
    VisualInertialEstimator vi(vc, noise, cam0_of(dir), state);
    const ReplayResult v = replay(dir, vi, state, noise);
    print(estimate ? "dynamic start, gyro bias estimated" : "dynamic start, zero gyro bias", v);
    const VisualInertialEstimatorCounters k = vi.counters();
    std::printf("init after %.2f s, dynamic starts %llu, resets %llu\n", vi.init_time_s(),
                static_cast<unsigned long long>(k.dynamic_starts), static_cast<unsigned long long>(k.resets));
    ate_m[estimate ? 1 : 0] = v.ate_rmse_m;
    if (!estimate) continue;
    EXPECT_EQ(k.dynamic_starts, 1U);
    EXPECT_LT(vi.init_time_s(), 2.0);
    EXPECT_LT(v.ate_rmse_m, 0.1);
    EXPECT_GT(status_share(v.publisher, EstimatorStatus::tracking), 0.5);
    EXPECT_EQ(k.resets, 0U);
  }
  EXPECT_LT(ate_m[1], ate_m[0]);
  fs::remove_all(dir);
}

// The fallback without the dynamic start: the estimator waits moving_start_after_s for stillness,
// then starts from the mean specific force with wide priors.
TEST(VisualInertialEstimatorReplay, StartsWhileMovingWithLoosePriors) {
  const fs::path dir = simulate_v102_from_20s("vio_fw_vi_moving_start");
  if (dir.empty()) GTEST_SKIP() << "V1_02_medium.txt is not here (the project's reference data)";
  const core::ImuNoise noise = noise_of(dir);
  VisualInertialEstimatorConfig vc = replay_test_config();
  vc.dynamic_init = false;
  rt::LatestValue<StateSnapshot> state;
  VisualInertialEstimator vi(vc, noise, cam0_of(dir), state);
  const ReplayResult v = replay(dir, vi, state, noise);
  print("moving start (V1_02 from 20 s)", v);
  const VisualInertialEstimatorCounters k = vi.counters();
  std::printf("init after %.2f s, moving starts %llu, resets %llu\n", vi.init_time_s(),
              static_cast<unsigned long long>(k.moving_starts), static_cast<unsigned long long>(k.resets));
  EXPECT_EQ(k.moving_starts, 1U);
  EXPECT_EQ(k.dynamic_starts, 0U);
  EXPECT_GE(vi.init_time_s(), vc.moving_start_after_s);
  EXPECT_LT(vi.init_time_s(), vc.moving_start_after_s + 1.5);
  EXPECT_LT(v.ate_rmse_m, 0.3);
  EXPECT_GT(status_share(v.publisher, EstimatorStatus::tracking), 0.5);
  EXPECT_EQ(k.resets, 0U);
  fs::remove_all(dir);
}

TEST(VisualInertialEstimatorReplay, AnyDatasetFromTheEnvironment) {
  const char* env = std::getenv("VIO_VI_DATASET");
  if (env == nullptr) GTEST_SKIP() << "set VIO_VI_DATASET=DIR to replay an EuRoC-format dataset";
  const fs::path dir(env);
  const core::ImuNoise noise = noise_of(dir);
  VisualInertialEstimatorConfig vc = replay_test_config();
  if (const char* s = std::getenv("VIO_VI_NOISE_SCALE")) vc.smoother.imu_noise_scale = std::atof(s);
  rt::LatestValue<StateSnapshot> vi_state;
  VisualInertialEstimator vi(vc, noise, cam0_of(dir), vi_state);
  const ReplayResult v = replay(dir, vi, vi_state, noise);
  print(dir.c_str(), v);
  const VisualInertialEstimatorCounters k = vi.counters();
  std::printf("frames seen %llu, used %llu, rejected %llu, keyframes %llu, resets %llu\n",
              static_cast<unsigned long long>(k.frames_seen), static_cast<unsigned long long>(k.frames_used),
              static_cast<unsigned long long>(k.frames_rejected), static_cast<unsigned long long>(k.keyframes),
              static_cast<unsigned long long>(k.resets));
}

}  // namespace
}  // namespace vio::firmware
