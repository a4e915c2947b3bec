// vio-firmware: the program that runs on the robot's compute board. Today it wires the replay
// driver into the real-time SensorPipeline; the estimator and the CAN publisher plug in behind the
// SampleSink and the pose channel as they are built.
#include <csignal>
#include <cstdio>
#include <exception>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "cli_options.hpp"
#include "run_stats.hpp"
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

// Stands in for the estimator until vio_core provides one: records the span of sensor time seen.
class SensorSpanSink final : public vio::firmware::SampleSink {
 public:
  void on_imu(const vio::hal::ImuSample& s) noexcept override {
    if (first_t_ns_ == 0) first_t_ns_ = s.t_ns;
    last_t_ns_ = s.t_ns;
  }
  void on_frame(const vio::hal::Frame& /*frame*/) noexcept override {}
  double span_s() const { return first_t_ns_ == 0 ? 0.0 : static_cast<double>(last_t_ns_ - first_t_ns_) * 1e-9; }

 private:
  std::int64_t first_t_ns_ = 0;
  std::int64_t last_t_ns_ = 0;
};

int run(const vio::firmware::CliOptions& opt) {
  using namespace vio;
  if (!opt.config_file.empty() || !opt.trajectory_out.empty() || !opt.can_log.empty()) {
    std::fprintf(stderr,
                 "vio-firmware: --config, --trajectory-out and --can-log need the estimator and the CAN "
                 "publisher, which this build does not have yet\n");
    return 2;
  }
  std::shared_ptr<const drivers::EurocDataset> dataset;
  try {
    dataset = std::make_shared<const drivers::EurocDataset>(drivers::EurocDataset::open(opt.replay_dir));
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
  SensorSpanSink sink;
  firmware::SensorPipelineConfig config;
  config.lossless = opt.speed <= 0.0;  // a replay at max speed must not lose anything
  firmware::SensorPipeline pipeline(imu, camera, sink, config);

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
  while (!pipeline.finished() && g_signal.load(std::memory_order_relaxed) == 0) {
    rt::sleep_for_ns(20 * rt::kNsPerMs);
  }
  pipeline.stop();

  firmware::RunStats stats;
  stats.wall_s = static_cast<double>(rt::monotonic_now_ns() - t0) * 1e-9;
  stats.pipeline = pipeline.stats();
  stats.frame_processing_ns = pipeline.frame_processing_ns().summary();
  stats.frame_handoff_ns = pipeline.frame_handoff_ns().summary();
  stats.data_span_s = sink.span_s();
  firmware::fill_process_figures(stats);
  if (!opt.quiet) std::printf("%s", firmware::to_summary(stats).c_str());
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
