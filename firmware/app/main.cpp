// vio-firmware: the program that runs on the robot's compute board. Today it wires the replay
// driver into the real-time SensorPipeline, with the IMU-only estimator stage (static start, then
// dead reckoning flagged inertial_only) until the visual-inertial smoother plugs in behind the
// SampleSink, and the pose publisher (CAN log, trajectory) on every IMU sample.
#include <csignal>
#include <cstdio>
#include <exception>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "cli_options.hpp"
#include "run_stats.hpp"
#include "vio/firmware/candump_log_bus.hpp"
#include "vio/firmware/euroc_sensor.hpp"
#include "vio/firmware/inertial_only_estimator.hpp"
#include "vio/firmware/pose_publisher.hpp"
#include "vio/drivers/replay/euroc_dataset.hpp"
#include "vio/drivers/replay/replay_camera.hpp"
#include "vio/drivers/replay/replay_clock.hpp"
#include "vio/drivers/replay/replay_imu.hpp"
#include "vio/firmware/sensor_pipeline.hpp"
#include "vio/rt/clock.hpp"
#include "vio/rt/rt_thread.hpp"

namespace {

std::atomic<int> g_signal{0};
static_assert(std::atomic<int>::is_always_lock_free, "the signal flag must be lock-free");

extern "C" void on_signal(int sig) { g_signal.store(sig, std::memory_order_relaxed); }

// Writes the published poses as TUM lines (t x y z qx qy qz qw, t in seconds); non-RT.
class TumWriter {
 public:
  explicit TumWriter(const std::string& path) : file_(path.empty() ? nullptr : std::fopen(path.c_str(), "w")) {}
  ~TumWriter() {
    if (file_ != nullptr) std::fclose(file_);
  }
  TumWriter(const TumWriter&) = delete;
  TumWriter& operator=(const TumWriter&) = delete;
  bool ok() const { return file_ != nullptr; }
  std::uint64_t drain(vio::firmware::PosePublisher& publisher) {
    std::uint64_t n = 0;
    vio::firmware::PublishedPose p;
    while (publisher.pop_pose(p)) {
      if (file_ != nullptr) {
        std::fprintf(file_, "%lld.%09lld %.6f %.6f %.6f %.9f %.9f %.9f %.9f\n",
                     static_cast<long long>(p.t_ns / 1'000'000'000), static_cast<long long>(p.t_ns % 1'000'000'000),
                     p.p_w_m[0], p.p_w_m[1], p.p_w_m[2], p.q_w_i[0], p.q_w_i[1], p.q_w_i[2], p.q_w_i[3]);
      }
      ++n;
    }
    if (file_ != nullptr) std::fflush(file_);
    return n;
  }

 private:
  std::FILE* file_;
};

int run(const vio::firmware::CliOptions& opt) {
  using namespace vio;
  if (!opt.config_file.empty()) {
    std::fprintf(stderr, "vio-firmware: --config: the board configuration file is not supported by this build yet; "
                         "a replay takes its calibration from the dataset's sensor.yaml files\n");
    return 2;
  }
  std::shared_ptr<const drivers::EurocDataset> dataset;
  try {
    dataset = std::make_shared<const drivers::EurocDataset>(drivers::EurocDataset::open(opt.replay_dir));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vio-firmware: %s\n", e.what());
    return 3;
  }
  core::ImuNoise noise;
  try {
    noise = firmware::load_euroc_imu(dataset->mav0() / "imu0" / "sensor.yaml").noise;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vio-firmware: %s\n", e.what());
    return 3;
  }
  const rt::MemoryLockReport mem = rt::lock_process_memory();
  if (!opt.quiet && !mem.ok) std::fprintf(stderr, "vio-firmware: warning: %s\n", mem.detail.c_str());

  drivers::ReplayClockOptions clock_options;
  clock_options.speed = opt.speed > 0.0 ? opt.speed : drivers::ReplayClockOptions::kMaxSpeed;
  clock_options.max_imu_lead_ns = 100 * rt::kNsPerMs;
  drivers::ReplayClock clock(clock_options);
  drivers::ReplayImu imu(dataset, clock);
  drivers::ReplayCamera camera(dataset, clock);
  std::unique_ptr<firmware::CandumpLogBus> can_bus;
  if (!opt.can_log.empty()) {
    try {
      can_bus = std::make_unique<firmware::CandumpLogBus>(opt.can_log, clock);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "vio-firmware: --can-log: %s\n", e.what());
      return 3;
    }
  }
  TumWriter trajectory(opt.trajectory_out);
  if (!opt.trajectory_out.empty() && !trajectory.ok()) {
    std::fprintf(stderr, "vio-firmware: --trajectory-out: cannot create '%s'\n", opt.trajectory_out.c_str());
    return 3;
  }
  rt::LatestValue<firmware::StateSnapshot> state;
  firmware::InertialOnlyEstimator estimator(noise, state);
  firmware::PosePublisher publisher(state, noise, can_bus.get(), firmware::PoseCanConfig{}, opt.speed <= 0.0);
  firmware::SensorPipelineConfig config;
  config.lossless = opt.speed <= 0.0;  // a replay at max speed must not lose anything
  if (opt.speed > 0.0) {
    // Paced like the board, so scheduled like the board: SCHED_FIFO above everything else, the
    // IMU-to-CAN path highest. (At max speed the threads never idle, and FIFO would starve the
    // machine; they stay SCHED_OTHER.) Without CAP_SYS_NICE each thread reports why and carries on.
    config.imu_thread.fifo_priority = 80;
    config.publisher_thread.fifo_priority = 78;
    config.camera_thread.fifo_priority = 70;
    config.estimator_thread.fifo_priority = 60;
  }
  firmware::SensorPipeline pipeline(imu, camera, estimator, config, &publisher);

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  const std::int64_t t0 = rt::monotonic_now_ns();
  if (const std::string err = pipeline.start(); !err.empty()) {
    std::fprintf(stderr, "vio-firmware: %s\n", err.c_str());
    return 4;
  }
  if (!opt.quiet) {
    std::printf("vio-firmware: replaying %s (%zu IMU samples, %zu frames of cam0) at %s\n",
                opt.replay_dir.c_str(), dataset->imu().size(), dataset->cam0().frames().size(),
                opt.speed > 0.0 ? (std::to_string(opt.speed) + "x").c_str() : "max speed");
  }
  // The main thread is the non-real-time health thread: it only watches and reports.
  std::uint64_t poses_written = 0;
  while (!pipeline.finished() && g_signal.load(std::memory_order_relaxed) == 0) {
    poses_written += trajectory.drain(publisher);
    rt::sleep_for_ns(5 * rt::kNsPerMs);
  }
  pipeline.stop();
  poses_written += trajectory.drain(publisher);
  const bool can_flushed = can_bus == nullptr || can_bus->flush();

  firmware::RunStats stats;
  stats.wall_s = static_cast<double>(rt::monotonic_now_ns() - t0) * 1e-9;
  stats.pipeline = pipeline.stats();
  stats.frame_processing_ns = pipeline.frame_processing_ns().summary();
  stats.frame_handoff_ns = pipeline.frame_handoff_ns().summary();
  stats.imu_to_can_ns = publisher.imu_to_can_ns().summary();
  stats.publisher = publisher.stats();
  stats.init_time_s = estimator.init_time_s();
  const auto& ps = stats.pipeline;
  stats.data_span_s = dataset->imu().empty() || ps.imu_processed == 0
                          ? 0.0
                          : static_cast<double>(dataset->imu()[ps.imu_processed - 1].t_ns - dataset->imu().front().t_ns) * 1e-9;
  firmware::fill_process_figures(stats);
  if (!opt.quiet) {
    std::printf("%s", firmware::to_summary(stats).c_str());
    if (!opt.trajectory_out.empty()) std::printf("trajectory: %llu poses -> %s\n", static_cast<unsigned long long>(poses_written), opt.trajectory_out.c_str());
    if (can_bus) std::printf("can log: %llu frames -> %s\n", static_cast<unsigned long long>(can_bus->lines_written()), opt.can_log.c_str());
  }
  if (!can_flushed) {
    std::fprintf(stderr, "vio-firmware: --can-log: writing '%s' failed\n", opt.can_log.c_str());
    return 5;
  }
  if (!opt.stats_out.empty()) {
    std::ofstream out(opt.stats_out);
    out << firmware::to_json(stats);
    if (!out) {
      std::fprintf(stderr, "vio-firmware: could not write --stats-out '%s'\n", opt.stats_out.c_str());
      return 5;
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const vio::firmware::CliParse parsed = vio::firmware::parse_cli(std::vector<std::string>(argv + 1, argv + argc));
  if (!parsed.options) {
    std::fprintf(parsed.exit_code == 0 ? stdout : stderr, "%s", parsed.message.c_str());
    return parsed.exit_code;
  }
  return run(*parsed.options);
}
