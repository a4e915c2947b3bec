#pragma once
// Test support for the fault matrix (issue 7): a vio-sim recording with faults, replayed through the
// real pipeline (ReplayImu/ReplayCamera -> SensorPipeline -> estimator, PosePublisher on every IMU
// sample, optionally onto a CAN bus), with the driver counters the cases assert on, and one
// machine-readable line per case for tools/fault-table.sh:
//   FAULT-TABLE | <case> | <expectation> | <measured>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "vi_replay_support.hpp"
#include "vio/core/imu/imu_range.hpp"
#include "vio/drivers/replay/euroc_dataset.hpp"
#include "vio/firmware/visual_inertial_estimator.hpp"
#include "vio/hal/camera.hpp"
#include "vio/hal/can_bus.hpp"
#include "vio/hal/imu.hpp"

namespace vio::firmware::test {

// Full scale of the simulator's IMU (an ADIS16448, as EuRoC's): what its imu_saturate fault clips to.
inline core::ImuRange sim_imu_range() { return core::ImuRange{tools::kGyroFullScaleRps, tools::kAccelFullScaleMps2}; }

struct FaultReplayOptions {
  drivers::EurocDatasetOptions dataset;
  core::ImuRange imu_range = sim_imu_range();  // the publisher's
  hal::CanBus* bus = nullptr;
  // Called every millisecond on the test thread while the replay runs (e.g. to break the bus).
  std::function<void(const PosePublisher&)> poll;
  double speed = drivers::ReplayClockOptions::kMaxSpeed;
  drivers::ReplayClock* clock = nullptr;  // the bus's clock when a bus is given; else an own one
  double give_up_s = 600.0;               // wall time after which the replay counts as hung
};

struct FaultReplay {
  ReplayResult r;
  hal::ImuStats imu;
  hal::CameraStats camera;
  std::string camera_error;  // ReplayCamera::last_error()
  std::size_t dataset_imu = 0, dataset_frames = 0;
  double wall_s = 0.0;
};

// Like vi_replay_support's replay(), with dataset options, a bus and the driver counters.
inline FaultReplay replay_faulty(const fs::path& dir, SampleSink& estimator, rt::LatestValue<StateSnapshot>& state,
                                 const core::ImuNoise& noise, const FaultReplayOptions& o = {}) {
  FaultReplay f;
  const std::int64_t wall0 = rt::monotonic_now_ns();
  const auto ds = std::make_shared<const drivers::EurocDataset>(drivers::EurocDataset::open(dir, o.dataset));
  f.dataset_imu = ds->imu().size();
  f.dataset_frames = ds->cam0().frames().size();
  drivers::ReplayClockOptions clock_options;
  clock_options.speed = o.speed;
  clock_options.max_imu_lead_ns = 100 * kMs;
  std::unique_ptr<drivers::ReplayClock> own_clock;
  drivers::ReplayClock* clock = o.clock;
  if (clock == nullptr) {
    own_clock = std::make_unique<drivers::ReplayClock>(clock_options);
    clock = own_clock.get();
  }
  drivers::ReplayImu imu(ds, *clock);
  drivers::ReplayCamera camera(ds, *clock);
  PosePublisher publisher(state, noise, o.bus, PoseCanConfig{}, false, o.imu_range);
  SensorPipelineConfig config;
  config.lossless = o.speed == drivers::ReplayClockOptions::kMaxSpeed;  // max speed: nothing may be lost
  // The visual front end on its own thread, as vio-firmware runs it.
  if (auto* vi = dynamic_cast<VisualInertialEstimator*>(&estimator)) config.frame_stage = &vi->front_end_stage();
  SensorPipeline pipeline(imu, camera, estimator, config, &publisher);
  EXPECT_EQ(pipeline.start(), "");
  const std::int64_t give_up = rt::monotonic_now_ns() + static_cast<std::int64_t>(o.give_up_s * 1e9);
  PublishedPose p;
  while (!pipeline.finished() && rt::monotonic_now_ns() < give_up) {
    while (publisher.pop_pose(p)) f.r.poses.push_back(p);
    if (o.poll) o.poll(publisher);
    rt::sleep_for_ns(kMs);
  }
  EXPECT_TRUE(pipeline.finished()) << "the replay did not reach the end (a hang)";
  pipeline.stop();
  while (publisher.pop_pose(p)) f.r.poses.push_back(p);
  f.r.t_first_ns = ds->imu().empty() ? 0 : ds->imu().front().t_ns;
  f.r.publisher = publisher.stats();
  f.r.pipeline = pipeline.stats();
  f.imu = imu.stats();
  f.camera = camera.stats();
  f.camera_error = camera.last_error();
  f.wall_s = static_cast<double>(rt::monotonic_now_ns() - wall0) * 1e-9;

  score_against_ground_truth(dir, f.r);
  return f;
}

// The corridor profile (starts at rest for the static initialisation), cameras at 1/`downscale` of
// EuRoC's 752x480: small enough that a case takes seconds, large enough for the front end.
inline tools::SimulationConfig fault_sim_config(const std::string& faults, double duration_s, int downscale = 2,
                                                std::uint64_t seed = 5) {
  tools::SimulationConfig c = tools::default_simulation_config();
  c.profile = "corridor";
  c.duration_s = duration_s;
  c.seed = seed;
  for (core::CameraCalibration& cam : c.cameras) cam = tools::downscaled_camera(cam, downscale);
  c.faults = tools::parse_fault_spec(faults);
  return c;
}

inline VisualInertialEstimatorConfig fault_vi_config() {
  VisualInertialEstimatorConfig vc = replay_test_config();
  vc.static_init.window_s = 0.5;  // the profile rests ~0.9 s once the simulator's guard time is cut off
  vc.imu_range = sim_imu_range();
  return vc;
}

// Time from the dataset's first IMU sample.
inline double rel_s(const ReplayResult& r, std::int64_t t_ns) { return static_cast<double>(t_ns - r.t_first_ns) * 1e-9; }

// Status transitions, for the log.
inline void print_transitions(const ReplayResult& r) {
  EstimatorStatus last = EstimatorStatus::initialising;
  for (const PublishedPose& p : r.poses) {
    if (p.status == last) continue;
    std::printf("  %.3f s: status %d\n", rel_s(r, p.t_ns), static_cast<int>(p.status));
    last = p.status;
  }
}

// Statuses of the published poses with sensor time in [a_s, b_s].
inline std::vector<EstimatorStatus> statuses_in(const ReplayResult& r, double a_s, double b_s) {
  std::vector<EstimatorStatus> out;
  for (const PublishedPose& p : r.poses) {
    const double t = rel_s(r, p.t_ns);
    if (t >= a_s && t <= b_s) out.push_back(p.status);
  }
  return out;
}
inline std::size_t count_status(const std::vector<EstimatorStatus>& v, EstimatorStatus s) {
  return static_cast<std::size_t>(std::count(v.begin(), v.end(), s));
}

// Seconds after t_s until the first tracking pose (1e9: never).
inline double seconds_to_tracking(const ReplayResult& r, double t_s) {
  for (const PublishedPose& p : r.poses) {
    const double t = rel_s(r, p.t_ns);
    if (t >= t_s && p.status == EstimatorStatus::tracking) return t - t_s;
  }
  return 1e9;
}

// The published trajectory is intact: strictly increasing stamps, finite positions, unit quaternions.
inline std::size_t broken_poses(const ReplayResult& r) {
  std::size_t bad = 0;
  for (std::size_t k = 0; k < r.poses.size(); ++k) {
    const PublishedPose& p = r.poses[k];
    if (k > 0 && p.t_ns <= r.poses[k - 1].t_ns) ++bad;
    double qn = 0.0;
    bool finite = true;
    for (double v : p.p_w_m) finite = finite && std::isfinite(v);
    for (double v : p.q_w_i) qn += v * v;
    if (!finite || std::abs(qn - 1.0) > 1e-6) ++bad;
  }
  return bad;
}

// Largest gap between consecutive published poses, in seconds (poses keep coming at IMU rate).
inline double max_pose_gap_s(const ReplayResult& r) {
  double g = 0.0;
  for (std::size_t k = 1; k < r.poses.size(); ++k) {
    g = std::max(g, static_cast<double>(r.poses[k].t_ns - r.poses[k - 1].t_ns) * 1e-9);
  }
  return g;
}

__attribute__((format(printf, 1, 2))) inline std::string format(const char* fmt, ...) {
  char buf[512];
  std::va_list args;
  va_start(args, fmt);
  std::vsnprintf(buf, sizeof buf, fmt, args);
  va_end(args);
  return buf;
}

// One row of the README's fault table; tools/fault-table.sh collects these from the test output.
inline void fault_table_row(const std::string& name, const std::string& expectation, const std::string& measured) {
  std::printf("FAULT-TABLE | %s | %s | %s\n", name.c_str(), expectation.c_str(), measured.c_str());
  std::fflush(stdout);
}

// The figures every VI case reports (status shares, resets, ATE, wall time).
inline std::string vi_measured(const FaultReplay& f, std::uint64_t resets) {
  const ReplayResult& r = f.r;
  return format("%llu poses / %llu IMU samples; tracking %.0f %%, inertial_only %.0f %%, lost %.0f %%; resets %llu; "
                "ATE rmse %.3f m over %.1f m; %.1f s wall",
                static_cast<unsigned long long>(r.publisher.epochs), static_cast<unsigned long long>(r.pipeline.imu_published),
                100 * status_share(r.publisher, EstimatorStatus::tracking),
                100 * status_share(r.publisher, EstimatorStatus::inertial_only),
                100 * status_share(r.publisher, EstimatorStatus::lost), static_cast<unsigned long long>(resets),
                r.ate_rmse_m, r.length_m, f.wall_s);
}

}  // namespace vio::firmware::test
