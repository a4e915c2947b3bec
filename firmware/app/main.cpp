// vio-firmware: the program that runs on the robot's compute board. Today it wires the replay
// driver into the real-time SensorPipeline, with the visual-inertial estimator stage (static start,
// front end + fixed-lag smoother, IMU-only fallback flagged inertial_only) behind the SampleSink,
// and the pose publisher (CAN log, trajectory) on every IMU sample. The board
// configuration (--config, docs/config.md) sets threads, CAN and calibration; the main thread is
// the health thread (signals, statistics, systemd notifications).
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "board_config.hpp"
#include "cli_options.hpp"
#include "exit_codes.hpp"
#include "replay_calibration.hpp"
#include "run_stats.hpp"
#include "signal_events.hpp"
#include "vio/firmware/candump_log_bus.hpp"
#include "vio/firmware/firmware_config.hpp"
#include "vio/firmware/visual_inertial_estimator.hpp"
#include "vio/firmware/pose_publisher.hpp"
#include "vio/drivers/replay/euroc_dataset.hpp"
#include "vio/drivers/replay/replay_camera.hpp"
#include "vio/drivers/replay/replay_clock.hpp"
#include "vio/drivers/replay/replay_imu.hpp"
#include "vio/firmware/sd_notify.hpp"
#include "vio/firmware/sensor_pipeline.hpp"
#include "vio/firmware/systemd_watchdog.hpp"
#include "vio/rt/clock.hpp"
#include "vio/rt/rt_thread.hpp"

namespace {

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

// --check-config FILE: the resolved configuration on stdout, or the error; nothing else runs.
int check_config(const std::string& file) {
  try {
    std::printf("%s", vio::firmware::to_yaml(vio::firmware::load_firmware_config(file)).c_str());
    return vio::firmware::kExitOk;
  } catch (const vio::firmware::ConfigError& e) {
    std::fprintf(stderr, "vio-firmware: invalid configuration: %s\n", e.what());
    return vio::firmware::kExitConfig;
  }
}

int run(const vio::firmware::CliOptions& opt) {
  using namespace vio;
  using firmware::kExitInput;
  // The configuration first: an invalid one exits before any device or the dataset is opened.
  firmware::FirmwareConfig cfg;
  if (!opt.config_file.empty()) {
    try {
      cfg = firmware::load_firmware_config(opt.config_file);
    } catch (const firmware::ConfigError& e) {
      std::fprintf(stderr, "vio-firmware: invalid configuration: %s\n", e.what());
      return firmware::kExitConfig;
    }
  }
  if (opt.replay_dir.empty()) {
    // Live sensors: the drivers named in sensors.* are not part of this build yet.
    if (cfg.sensors.camera.driver == firmware::CameraDriver::replay || cfg.sensors.imu.driver == firmware::ImuDriver::replay) {
      std::fprintf(stderr, "vio-firmware: %s: sensors.*.driver replay needs --replay DIR\n", opt.config_file.c_str());
      return firmware::kExitUsage;
    }
    std::fprintf(stderr, "vio-firmware: live sensors (camera driver %s, IMU driver %s) are not supported by this build "
                         "yet; run a replay with --replay DIR\n",
                 std::string(firmware::to_string(cfg.sensors.camera.driver)).c_str(),
                 std::string(firmware::to_string(cfg.sensors.imu.driver)).c_str());
    return firmware::kExitDriver;
  }
  const bool quiet = opt.quiet || cfg.logging.quiet;
  const std::string stats_out = !opt.stats_out.empty() ? opt.stats_out : cfg.stats.out;
  if (const auto dir = std::filesystem::path(stats_out).parent_path(); !stats_out.empty() && !dir.empty() &&
                                                                       !std::filesystem::is_directory(dir)) {
    // Found now, not after an hour of running (stats.out in /run/vio-firmware/ exists under systemd).
    std::fprintf(stderr, "vio-firmware: statistics output '%s': folder '%s' does not exist\n", stats_out.c_str(),
                 dir.c_str());
    return kExitInput;
  }
  // Blocks SIGTERM/SIGINT/SIGUSR1 before any thread exists; the health loop below takes them.
  firmware::SignalEvents signals;

  std::shared_ptr<const drivers::EurocDataset> dataset;
  try {
    dataset = std::make_shared<const drivers::EurocDataset>(drivers::EurocDataset::open(opt.replay_dir));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vio-firmware: %s\n", e.what());
    return kExitInput;
  }
  // The configuration's calibration, when it has one, replaces the dataset's sensor.yaml files.
  firmware::ReplayCalibration calibration;
  try {
    calibration = firmware::resolve_replay_calibration(cfg, dataset->mav0());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vio-firmware: %s\n", e.what());
    return kExitInput;
  }
  const core::ImuNoise& noise = calibration.imu;
  const rt::MemoryLockReport mem = rt::lock_process_memory();
  if (!quiet && !mem.ok) std::fprintf(stderr, "vio-firmware: warning: %s\n", mem.detail.c_str());

  drivers::ReplayClockOptions clock_options;
  clock_options.speed = opt.speed > 0.0 ? opt.speed : drivers::ReplayClockOptions::kMaxSpeed;
  clock_options.max_imu_lead_ns = 100 * rt::kNsPerMs;
  drivers::ReplayClock clock(clock_options);
  drivers::ReplayImu imu(dataset, clock);
  drivers::ReplayCamera camera(dataset, clock);
  std::unique_ptr<firmware::CandumpLogBus> can_bus;
  if (!opt.can_log.empty()) {
    try {
      can_bus = std::make_unique<firmware::CandumpLogBus>(opt.can_log, clock, cfg.can.interface);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "vio-firmware: --can-log: %s\n", e.what());
      return kExitInput;
    }
  }
  TumWriter trajectory(opt.trajectory_out);
  if (!opt.trajectory_out.empty() && !trajectory.ok()) {
    std::fprintf(stderr, "vio-firmware: --trajectory-out: cannot create '%s'\n", opt.trajectory_out.c_str());
    return kExitInput;
  }
  rt::LatestValue<firmware::StateSnapshot> state;
  firmware::VisualInertialEstimatorConfig estimator_config;
  estimator_config.front_end = cfg.frontend;
  estimator_config.smoother = cfg.smoother;
  std::unique_ptr<firmware::VisualInertialEstimator> estimator_owner;
  try {
    estimator_owner = std::make_unique<firmware::VisualInertialEstimator>(estimator_config, noise, calibration.cam0, state);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vio-firmware: estimator: %s\n", e.what());
    return firmware::kExitConfig;
  }
  firmware::VisualInertialEstimator& estimator = *estimator_owner;
  firmware::PosePublisher publisher(state, noise, can_bus.get(), firmware::pose_can_config(cfg), opt.speed <= 0.0);
  // Paced like the board, so scheduled like the board: threads.* (defaults SCHED_FIFO above
  // everything else, the IMU-to-CAN path highest). At max speed the threads never idle, and FIFO
  // would starve the machine: they stay SCHED_OTHER. Without CAP_SYS_NICE each thread reports why
  // and carries on.
  firmware::SensorPipelineConfig config = firmware::pipeline_config(cfg, opt.speed > 0.0);
  config.lossless = opt.speed <= 0.0;  // a replay at max speed must not lose anything
  firmware::SensorPipeline pipeline(imu, camera, estimator, config, &publisher);

  const std::int64_t t0 = rt::monotonic_now_ns();
  if (const std::string err = pipeline.start(); !err.empty()) {
    std::fprintf(stderr, "vio-firmware: %s\n", err.c_str());
    return firmware::kExitDriver;
  }
  if (const std::string err = firmware::place_current_thread(cfg.threads.health); !err.empty() && !quiet) {
    std::fprintf(stderr, "vio-firmware: warning: health thread: %s\n", err.c_str());
  }
  const std::string what = "replaying " + opt.replay_dir + " at " +
                           (opt.speed > 0.0 ? std::to_string(opt.speed) + "x" : std::string("max speed"));
  if (!quiet) {
    std::printf("vio-firmware: %s (%zu IMU samples, %zu frames of cam0)\n", what.c_str(), dataset->imu().size(),
                dataset->cam0().frames().size());
  }
  const firmware::SdNotify notify = firmware::SdNotify::from_environment();
  firmware::SystemdWatchdog watchdog(notify, firmware::SdNotify::watchdog_usec_from_environment());
  if (notify.enabled()) notify.send("READY=1\nSTATUS=" + what);

  auto collect_stats = [&] {
    firmware::RunStats s;
    s.wall_s = static_cast<double>(rt::monotonic_now_ns() - t0) * 1e-9;
    s.pipeline = pipeline.stats();
    s.frame_processing_ns = pipeline.frame_processing_ns().summary();
    s.frame_handoff_ns = pipeline.frame_handoff_ns().summary();
    s.imu_to_can_ns = publisher.imu_to_can_ns().summary();
    s.publisher = publisher.stats();
    s.init_time_s = estimator.init_time_s();
    s.estimator_resets = estimator.counters().resets;
    const auto& ps = s.pipeline;
    s.data_span_s = dataset->imu().empty() || ps.imu_processed == 0
                        ? 0.0
                        : static_cast<double>(dataset->imu()[ps.imu_processed - 1].t_ns - dataset->imu().front().t_ns) * 1e-9;
    firmware::fill_process_figures(s);
    return s;
  };
  auto write_stats = [&](const firmware::RunStats& s) {
    if (stats_out.empty()) return true;
    if (const std::string err = firmware::write_file_atomically(stats_out, firmware::to_json(s)); !err.empty()) {
      std::fprintf(stderr, "vio-firmware: could not write --stats-out: %s\n", err.c_str());
      return false;
    }
    return true;
  };

  // The main thread is the non-real-time health thread: it only watches and reports.
  std::uint64_t poses_written = 0;
  const std::int64_t stats_period_ns = static_cast<std::int64_t>(cfg.stats.interval_s * 1e9);
  std::int64_t next_stats_ns = t0 + stats_period_ns;
  while (!pipeline.finished()) {
    poses_written += trajectory.drain(publisher);
    const firmware::SignalEvents::Event ev = signals.wait(5 * rt::kNsPerMs);
    if (ev == firmware::SignalEvents::Event::stop) break;
    const std::int64_t now = rt::monotonic_now_ns();
    if (ev == firmware::SignalEvents::Event::write_stats || (stats_period_ns > 0 && now >= next_stats_ns)) {
      write_stats(collect_stats());
      next_stats_ns = now + stats_period_ns;
    }
    const auto ps = publisher.stats();
    watchdog.tick(now, pipeline.progress(), what + ": " + std::to_string(ps.epochs) + " poses");
  }
  if (notify.enabled()) notify.send("STOPPING=1");
  pipeline.stop();
  poses_written += trajectory.drain(publisher);
  const bool can_flushed = can_bus == nullptr || can_bus->flush();

  const firmware::RunStats stats = collect_stats();
  if (!quiet) {
    std::printf("%s", firmware::to_summary(stats).c_str());
    if (!opt.trajectory_out.empty()) std::printf("trajectory: %llu poses -> %s\n", static_cast<unsigned long long>(poses_written), opt.trajectory_out.c_str());
    if (can_bus) std::printf("can log: %llu frames -> %s\n", static_cast<unsigned long long>(can_bus->lines_written()), opt.can_log.c_str());
  }
  if (!can_flushed) {
    std::fprintf(stderr, "vio-firmware: --can-log: writing '%s' failed\n", opt.can_log.c_str());
    return firmware::kExitOutput;
  }
  if (!write_stats(stats)) return firmware::kExitOutput;
  return firmware::kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  const vio::firmware::CliParse parsed = vio::firmware::parse_cli(std::vector<std::string>(argv + 1, argv + argc));
  if (!parsed.options) {
    std::fprintf(parsed.exit_code == 0 ? stdout : stderr, "%s", parsed.message.c_str());
    return parsed.exit_code;
  }
  if (!parsed.options->check_config.empty()) return check_config(parsed.options->check_config);
  return run(*parsed.options);
}
