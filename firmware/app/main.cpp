// vio-firmware: the program that runs on the robot's compute board. It reads the board
// configuration (--config, docs/config.md), builds the sensor sources (live drivers, or a dataset
// with --replay: live_sources.hpp, replay_sources.hpp), the visual-inertial estimator stage (static
// start, front end + fixed-lag smoother, IMU-only fallback flagged inertial_only) behind the
// pipeline's SampleSink, the pose publisher (CAN, trajectory) on every IMU sample and, with
// --record, the recorder on the pipeline's sensor tap. The main thread is the health thread
// (signals, statistics, systemd notifications). With a CAN input (the SocketCAN bus live, --can-in in
// a replay) the CAN receive thread (vio-can-rx) takes VIO_Command and VIO_WheelSpeed frames; the
// commands go to the publisher, which answers them (firmware/can/README.md "Commands").
#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "board_config.hpp"
#include "cli_options.hpp"
#include "exit_codes.hpp"
#include "live_sources.hpp"
#include "process_memory_setup.hpp"
#include "recording_layout.hpp"
#include "replay_sources.hpp"
#include "run_stats.hpp"
#include "sensor_recorder.hpp"
#include "signal_events.hpp"
#include "tum_writer.hpp"
#include "vio/firmware/can_command_queue.hpp"
#include "vio/firmware/can_inbound_receiver.hpp"
#include "vio/firmware/firmware_config.hpp"
#include "vio/firmware/pose_publisher.hpp"
#include "vio/firmware/sd_notify.hpp"
#include "vio/firmware/sensor_pipeline.hpp"
#include "vio/firmware/systemd_watchdog.hpp"
#include "vio/firmware/visual_inertial_estimator.hpp"
#include "vio/rt/clock.hpp"
#include "vio/rt/rt_thread.hpp"

namespace {

// A VIO_Command reset, from the publisher thread to the estimator (an atomic request it acts on at
// its first IMU sample after the command's reception).
class EstimatorReset final : public vio::firmware::ResetRequestTarget {
 public:
  explicit EstimatorReset(vio::firmware::VisualInertialEstimator& e) : estimator_(e) {}
  bool request_reset(std::int64_t received_t_ns) noexcept override { return estimator_.request_reset(received_t_ns); }

 private:
  vio::firmware::VisualInertialEstimator& estimator_;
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
  // Before any thread exists (thread stacks, malloc arenas, OpenCV's worker pool): they decide how
  // much memory the lock below holds.
  const std::vector<std::string> memory_warnings = firmware::prepare_process_memory();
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
  const bool live = opt.replay_dir.empty();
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

  // Sources: the board's drivers, or a dataset.
  firmware::SourcesResult built = live ? firmware::make_live_sources(cfg, opt) : firmware::make_replay_sources(cfg, opt);
  if (!built.sources) {
    std::fprintf(stderr, "vio-firmware: %s\n", built.error.c_str());
    return built.exit_code;
  }
  firmware::SensorSources& sources = *built.sources;
  const core::ImuNoise& noise = sources.calibration().imu;
  const rt::MemoryLockReport mem = firmware::lock_firmware_memory();
  if (!quiet) {
    for (const auto& w : memory_warnings) std::fprintf(stderr, "vio-firmware: warning: %s\n", w.c_str());
    if (!mem.ok) std::fprintf(stderr, "vio-firmware: warning: %s\n", mem.detail.c_str());
  }

  firmware::TumWriter trajectory(opt.trajectory_out);
  if (!opt.trajectory_out.empty() && !trajectory.ok()) {
    std::fprintf(stderr, "vio-firmware: --trajectory-out: cannot create '%s'\n", opt.trajectory_out.c_str());
    return kExitInput;
  }
  // Estimator and publisher.
  rt::LatestValue<firmware::StateSnapshot> state;
  firmware::VisualInertialEstimatorConfig estimator_config;
  estimator_config.front_end = cfg.frontend;
  estimator_config.smoother = cfg.smoother;
  estimator_config.dynamic_init = cfg.initialization.dynamic;
  estimator_config.dynamic_init_config.min_window_s = cfg.initialization.dynamic_window_s;
  estimator_config.dynamic_init_config.min_frame_spacing_s = cfg.initialization.dynamic_frame_spacing_s;
  estimator_config.moving_start_after_s = cfg.initialization.moving_start_after_s;
  constexpr double kDegToRad = 0.017453292519943295, kGravityMps2 = 9.80665;
  estimator_config.imu_range = core::ImuRange{cfg.sensors.imu.gyro_range_dps * kDegToRad, cfg.sensors.imu.accel_range_g * kGravityMps2};
  std::unique_ptr<firmware::VisualInertialEstimator> estimator_owner;
  try {
    estimator_owner =
        std::make_unique<firmware::VisualInertialEstimator>(estimator_config, noise, sources.calibration().cam0, state,
                                                            sources.calibration().cam1 ? &*sources.calibration().cam1 : nullptr);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vio-firmware: estimator: %s\n", e.what());
    return firmware::kExitConfig;
  }
  firmware::VisualInertialEstimator& estimator = *estimator_owner;
  firmware::PosePublisher publisher(state, noise, sources.can_bus(), firmware::pose_can_config(cfg), sources.lossless(),
                                    estimator_config.imu_range);
  // Inbound CAN: the receive thread -> commands -> the publisher (the only sender), which answers.
  // A lossless replay's publisher may lag the input by seconds: it waits for each command's time.
  firmware::CanCommandQueue commands;
  EstimatorReset estimator_reset(estimator);
  publisher.connect_commands(commands, &estimator_reset, sources.lossless() ? INT64_MAX : 1'000'000'000,
                             cfg.smoother.non_holonomic.forward_i);
  std::unique_ptr<firmware::InboundCanReceiver> can_receiver;
  if (hal::CanBus* in = sources.can_input(); in != nullptr) {
    // VIO_WheelSpeed to the estimator's wheel-speed factor when configured (else counted only).
    can_receiver = std::make_unique<firmware::InboundCanReceiver>(
        *in, commands, firmware::inbound_can_config(cfg, sources.paced()),
        cfg.smoother.wheel_speed.enabled ? &estimator : nullptr);
  }

  // --record: the recorder on the pipeline's sensor tap.
  std::unique_ptr<firmware::SensorRecorder> recorder;
  if (!opt.record_dir.empty()) {
    try {
      firmware::SensorRecorderConfig rc;
      rc.width = static_cast<std::uint32_t>(cfg.sensors.camera.width_px);
      rc.height = static_cast<std::uint32_t>(cfg.sensors.camera.height_px);
      rc.format = hal::PixelFormat::grey8;  // the live camera converts to grey8
      recorder = std::make_unique<firmware::SensorRecorder>(
          opt.record_dir, firmware::recording_layout(cfg, sources.calibration()), rc);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "vio-firmware: --record: %s\n", e.what());
      return kExitInput;
    }
  }

  // Pipeline. Paced sources are scheduled like the board: threads.* (defaults SCHED_FIFO above
  // everything else, the IMU-to-CAN path highest). A replay at max speed never idles, and FIFO
  // would starve the machine: its threads stay SCHED_OTHER. Without CAP_SYS_NICE each thread
  // reports why and carries on.
  firmware::SensorPipelineConfig config = firmware::pipeline_config(cfg, sources.paced());
  config.lossless = sources.lossless();  // a replay at max speed must not lose anything
  config.tap = recorder.get();
  config.frame_stage = &estimator.front_end_stage();  // the front end on its own thread (threads.frontend)
  firmware::SensorPipeline pipeline(sources.imu(), sources.camera(), estimator, config, &publisher);

  std::string can_rx_report;  // for the statistics' "threads", like the pipeline's threads
  if (can_receiver) {
    if (const std::string err = can_receiver->start(); !err.empty() && !quiet) {
      std::fprintf(stderr, "vio-firmware: warning: %s\n", err.c_str());
    }
    if (const rt::RtThreadReport* r = can_receiver->thread_report(); r != nullptr) can_rx_report = r->to_string();
  }
  const std::int64_t t0 = rt::monotonic_now_ns();
  if (const std::string err = pipeline.start(); !err.empty()) {
    const std::string detail = sources.start_failure_detail();
    std::fprintf(stderr, "vio-firmware: %s%s%s\n", err.c_str(), detail.empty() ? "" : ": ", detail.c_str());
    return firmware::kExitDriver;
  }
  if (const std::string err = firmware::place_current_thread(cfg.threads.health); !err.empty() && !quiet) {
    std::fprintf(stderr, "vio-firmware: warning: health thread: %s\n", err.c_str());
  }
  const std::string what = sources.describe() + (recorder ? ", recording to " + opt.record_dir : std::string());
  if (!quiet) std::printf("vio-firmware: %s\n", what.c_str());
  const firmware::SdNotify notify = firmware::SdNotify::from_environment();
  firmware::SystemdWatchdog watchdog(notify, firmware::SdNotify::watchdog_usec_from_environment());
  if (notify.enabled()) notify.send("READY=1\nSTATUS=" + what);

  auto collect_stats = [&] {
    firmware::RunStats s;
    s.wall_s = static_cast<double>(rt::monotonic_now_ns() - t0) * 1e-9;
    s.pipeline = pipeline.stats();
    if (!can_rx_report.empty()) s.pipeline.thread_reports.push_back(can_rx_report);
    s.frame_processing_ns = pipeline.frame_processing_ns().summary();
    s.frame_cpu_ns = pipeline.frame_cpu_ns().summary();
    s.frontend_ns = pipeline.frame_stage_ns().summary();
    s.frame_handoff_ns = pipeline.frame_handoff_ns().summary();
    s.imu_to_can_ns = publisher.imu_to_can_ns().summary();
    s.publisher = publisher.stats();
    s.init_time_s = estimator.init_time_s();
    // The start after power-on (a start after a requested reset is a restart, counted in reset_count).
    s.moving_start = estimator.counters().first_start == 2;
    s.dynamic_start = estimator.counters().first_start == 3;
    s.time_offset_ms = 1e3 * estimator.time_offset_s();
    if (cfg.smoother.estimate_time_offset) s.time_offset_sigma_ms = 1e3 * estimator.time_offset_sigma_s();
    s.time_offset_clamps = estimator.time_offset_clamps();
    if (cfg.smoother.estimate_extrinsics) {
      s.extrinsic_estimated = true;
      const Eigen::Matrix<double, 6, 1> xi = estimator.extrinsic_correction(), sigma = estimator.extrinsic_sigma();
      for (int i = 0; i < 3; ++i) {
        const auto k = static_cast<std::size_t>(i);
        s.extrinsic_rotation_deg[k] = xi[i] * 180.0 / M_PI;
        s.extrinsic_translation_m[k] = xi[3 + i];
        s.extrinsic_rotation_sigma_deg[k] = sigma[i] * 180.0 / M_PI;
        s.extrinsic_translation_sigma_m[k] = sigma[3 + i];
      }
    }
    s.lossless = sources.lossless();
    const firmware::VisualInertialEstimatorCounters counters = estimator.counters();
    s.estimator_resets = counters.resets;
    if (can_receiver) s.can_in = can_receiver->stats();
    s.wheel_speeds_used = counters.wheel_speeds_used;
    s.wheel_speeds_refused = counters.wheel_speeds_refused;
    s.wheel_speeds_dropped = counters.wheel_speeds_dropped;
    s.reprojection_rms_px_mean = counters.reprojection_rms_px_mean;
    s.reprojection_rms_px_recent = counters.reprojection_rms_px_recent;
    s.solves = counters.solves;
    s.data_span_s = sources.data_span_s(s.pipeline, s.wall_s);
    if (recorder) s.recording = recorder->stats();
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

  // Health loop: the main thread is the non-real-time health thread; it only watches and reports.
  std::uint64_t poses_written = 0;
  const std::int64_t stats_period_ns = static_cast<std::int64_t>(cfg.stats.interval_s * 1e9);
  std::int64_t next_stats_ns = t0 + stats_period_ns;
  const std::int64_t end_ns = opt.duration_s > 0.0 ? t0 + static_cast<std::int64_t>(opt.duration_s * 1e9) : INT64_MAX;
  while (!pipeline.finished()) {
    poses_written += trajectory.drain(publisher);
    const firmware::SignalEvents::Event ev = signals.wait(5 * rt::kNsPerMs);
    if (ev == firmware::SignalEvents::Event::stop) break;
    const std::int64_t now = rt::monotonic_now_ns();
    if (now >= end_ns) break;  // --duration: as on SIGTERM
    if (ev == firmware::SignalEvents::Event::write_stats || (stats_period_ns > 0 && now >= next_stats_ns)) {
      write_stats(collect_stats());
      next_stats_ns = now + stats_period_ns;
    }
    const auto ps = publisher.stats();
    std::vector<firmware::ThreadProgress> progress = pipeline.progress();
    if (can_receiver) progress.push_back(can_receiver->progress());
    watchdog.tick(now, progress, what + ": " + std::to_string(ps.epochs) + " poses");
  }
  if (notify.enabled()) notify.send("STOPPING=1");
  pipeline.stop();
  if (can_receiver) can_receiver->stop();
  poses_written += trajectory.drain(publisher);
  const bool can_flushed = sources.flush_can();
  std::optional<firmware::SensorRecorderStats> recorded;
  if (recorder) recorded = recorder->finish();

  firmware::RunStats stats = collect_stats();
  if (recorded) stats.recording = *recorded;
  if (!quiet) {
    std::printf("%s", firmware::to_summary(stats).c_str());
    if (!opt.trajectory_out.empty()) std::printf("trajectory: %llu poses -> %s\n", static_cast<unsigned long long>(poses_written), opt.trajectory_out.c_str());
    if (const std::string can = sources.can_summary(); !can.empty()) std::printf("%s\n", can.c_str());
  }
  if (!can_flushed) {
    std::fprintf(stderr, "vio-firmware: --can-log: writing '%s' failed\n", opt.can_log.c_str());
    return firmware::kExitOutput;
  }
  if (recorded && recorded->write_errors > 0) {
    std::fprintf(stderr, "vio-firmware: --record: %llu writes to '%s' failed, the first: %s\n",
                 static_cast<unsigned long long>(recorded->write_errors), opt.record_dir.c_str(),
                 recorded->first_error.c_str());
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
