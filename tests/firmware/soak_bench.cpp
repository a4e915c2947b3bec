// Soak benchmark (issue 7, label bench): a long vio-sim corridor recording replayed through the real
// pipeline (ReplayImu/ReplayCamera -> SensorPipeline -> VisualInertialEstimator, PosePublisher ->
// FakeCanBus drained like a wire), sampling the process while it runs:
//   * RSS (/proc/self/statm) and open file descriptors (/proc/self/fd) once a second of wall time,
//   * IMU-read-to-pose-published latency (each sample, from the IMU thread's read instant to the
//     return of PosePublisher::on_imu, which sends the CAN frames) and frame processing time
//     (VisualInertialEstimator::on_frame), each into one histogram per tenth of the run,
//   * IMU samples dropped, status shares.
// Asserts (exit 1 when one fails): RSS growth < 1 MB after the first tenth (warm-up), no fd growth
// after it, zero IMU samples dropped, and flat latency: p50 and p99 of the last tenth within 1.5x
// (+ 50 us for the IMU path, + 2 ms for frames) of the second tenth's (the IMU path only when paced:
// at max speed it measures the replay's lead queue).
//   soak_bench --duration S [--speed max|X] [--load N] [--downscale N] [--dataset DIR] [--keep DIR]
// --duration: seconds of data to simulate (cameras at 1/--downscale of 752x480, default 2: 376x240,
// 20 Hz, no motion blur) unless --dataset is given;
// --speed: max (lossless) or a multiple of real time (live-like: the pipeline drops when late);
// --load N: N busy-loop threads for the whole run (a load generator when stress-ng is not there).
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <charconv>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "vio/drivers/fake_can_bus.hpp"
#include "vio/drivers/replay/euroc_dataset.hpp"
#include "vio/drivers/replay/replay_camera.hpp"
#include "vio/drivers/replay/replay_clock.hpp"
#include "vio/drivers/replay/replay_imu.hpp"
#include "vio/firmware/euroc_sensor.hpp"
#include "vio/firmware/pose_publisher.hpp"
#include "vio/firmware/sensor_pipeline.hpp"
#include "vio/firmware/visual_inertial_estimator.hpp"
#include "vio/rt/clock.hpp"
#include "vio/rt/latency_histogram.hpp"
#include "vio/tools/sim/simulator.hpp"

namespace {
namespace fs = std::filesystem;
using namespace vio;
constexpr int kParts = 10;

struct Range {
  std::int64_t t0_ns = 0, t1_ns = 1;
  int part_of(std::int64_t t_ns) const {
    const double u = static_cast<double>(t_ns - t0_ns) / static_cast<double>(t1_ns - t0_ns);
    return std::clamp(static_cast<int>(u * kParts), 0, kParts - 1);
  }
};

// Times VisualInertialEstimator::on_frame per tenth of the run (estimator thread).
class TimedEstimator final : public firmware::SampleSink {
 public:
  TimedEstimator(firmware::SampleSink& inner, const Range& range) : inner_(inner), range_(range) {}
  void on_imu(const hal::ImuSample& s) noexcept override { inner_.on_imu(s); }
  void on_frame(const hal::Frame& f) noexcept override {
    const std::int64_t t0 = rt::monotonic_now_ns();
    inner_.on_frame(f);
    frame_ns[static_cast<std::size_t>(range_.part_of(f.info.t_ns))].record(rt::monotonic_now_ns() - t0);
  }
  std::array<rt::LatencyHistogram, kParts> frame_ns;

 private:
  firmware::SampleSink& inner_;
  const Range& range_;
};

// IMU read -> PosePublisher::on_imu returned (pose propagated, CAN frames sent), per tenth.
class TimedPublisher final : public firmware::ImuObserver {
 public:
  TimedPublisher(firmware::PosePublisher& inner, const Range& range) : inner_(inner), range_(range) {}
  void on_imu(const hal::ImuSample& s, std::int64_t read_mono_ns) noexcept override {
    inner_.on_imu(s, read_mono_ns);
    imu_ns[static_cast<std::size_t>(range_.part_of(s.t_ns))].record(rt::monotonic_now_ns() - read_mono_ns);
  }
  std::array<rt::LatencyHistogram, kParts> imu_ns;

 private:
  firmware::PosePublisher& inner_;
  const Range& range_;
};

double rss_mb() {
  std::ifstream f("/proc/self/statm");
  long size = 0, resident = 0;
  f >> size >> resident;
  return static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGESIZE)) / 1e6;
}
int open_fds() {
  int n = 0;
  std::error_code ec;
  for (auto it = fs::directory_iterator("/proc/self/fd", ec); !ec && it != fs::directory_iterator(); it.increment(ec)) ++n;
  return n - 1;  // the directory_iterator's own descriptor
}

struct Args {
  double duration_s = 600.0;
  double speed = drivers::ReplayClockOptions::kMaxSpeed;
  int load = 0;
  int downscale = 2;
  std::string dataset, keep;
};

[[noreturn]] void usage(const std::string& why) {
  std::fprintf(stderr, "soak_bench: %s\nusage: soak_bench --duration S [--speed max|X] [--load N] [--downscale N] [--dataset DIR] [--keep DIR]\n",
               why.c_str());
  std::exit(2);
}

double number(std::string_view flag, const char* v) {
  double d = 0.0;
  const std::string_view s(v);
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), d);
  if (ec != std::errc() || p != s.data() + s.size() || !(d >= 0.0)) usage(std::string(flag) + " '" + v + "': expected a number >= 0");
  return d;
}

Args parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string_view f = argv[i];
    if (i + 1 >= argc) usage(std::string(f) + ": missing value");
    const char* v = argv[++i];
    if (f == "--duration") a.duration_s = number(f, v);
    else if (f == "--speed") a.speed = std::string_view(v) == "max" ? drivers::ReplayClockOptions::kMaxSpeed : number(f, v);
    else if (f == "--load") a.load = static_cast<int>(number(f, v));
    else if (f == "--downscale") a.downscale = std::max(1, static_cast<int>(number(f, v)));
    else if (f == "--dataset") a.dataset = v;
    else if (f == "--keep") a.keep = v;
    else usage("unknown argument '" + std::string(f) + "'");
  }
  if (!(a.duration_s >= 10.0) && a.dataset.empty()) usage("--duration: expected >= 10 s");
  return a;
}

}  // namespace

int main(int argc, char** argv) {
  const Args args = parse(argc, argv);
  fs::path dir = args.dataset;
  bool remove_dir = false;
  if (dir.empty()) {
    dir = args.keep.empty() ? fs::temp_directory_path() / ("vio_soak_" + std::to_string(::getpid())) : fs::path(args.keep);
    remove_dir = args.keep.empty();
    fs::remove_all(dir);
    tools::SimulationConfig c = tools::default_simulation_config();
    c.profile = "corridor";
    c.duration_s = args.duration_s;
    c.seed = 11;
    c.photometric.blur_max_subframes = 1;
    for (core::CameraCalibration& cam : c.cameras) cam = tools::downscaled_camera(cam, args.downscale);
    const std::int64_t t0 = rt::monotonic_now_ns();
    tools::Simulator sim(c);
    tools::EurocDatasetSink sink(dir, c);
    const tools::SimulationStats st = sim.run(sink);
    std::printf("soak: simulated %.0f s (%zu IMU rows, %zu frames %dx%d) in %.0f s\n", args.duration_s, st.imu_rows,
                st.frames_written, c.cameras[0].width_px, c.cameras[0].height_px, static_cast<double>(rt::monotonic_now_ns() - t0) * 1e-9);
  }

  std::atomic<bool> loading{args.load > 0};
  std::vector<std::thread> load;
  for (int k = 0; k < args.load; ++k) {
    load.emplace_back([&loading] {
      volatile std::uint64_t x = 0;
      while (loading.load(std::memory_order_relaxed)) x = x + 1;
    });
  }

  int rc = 0;
  {
    const auto ds = std::make_shared<const drivers::EurocDataset>(drivers::EurocDataset::open(dir));
    Range range;
    range.t0_ns = ds->imu().front().t_ns;
    range.t1_ns = ds->imu().back().t_ns + 1;
    const double span_s = static_cast<double>(range.t1_ns - range.t0_ns) * 1e-9;
    firmware::EurocCamera cam = firmware::load_euroc_camera(dir / "mav0" / "cam0" / "sensor.yaml");
    const firmware::EurocImu imu_cal = firmware::load_euroc_imu(dir / "mav0" / "imu0" / "sensor.yaml");
    cam.calibration.T_i_c = imu_cal.T_B_i.inverse() * cam.T_B_c;

    drivers::ReplayClockOptions clock_options;
    clock_options.speed = args.speed;
    clock_options.max_imu_lead_ns = 100'000'000;
    drivers::ReplayClock clock(clock_options);
    drivers::ReplayImu imu(ds, clock);
    drivers::ReplayCamera camera(ds, clock);
    drivers::FakeCanBus bus(clock, 4096);
    rt::LatestValue<firmware::StateSnapshot> state;
    firmware::VisualInertialEstimatorConfig vc;
    vc.static_init.window_s = 0.5;
    firmware::VisualInertialEstimator vi(vc, imu_cal.noise, cam.calibration, state);
    TimedEstimator timed_vi(vi, range);
    firmware::PosePublisher publisher(state, imu_cal.noise, &bus, firmware::PoseCanConfig{});
    TimedPublisher timed_pub(publisher, range);
    firmware::SensorPipelineConfig config;
    config.lossless = args.speed == drivers::ReplayClockOptions::kMaxSpeed;
    firmware::SensorPipeline pipeline(imu, camera, timed_vi, config, &timed_pub);

    std::array<double, kParts> rss_max{}, rss_min{};
    rss_min.fill(1e300);
    std::array<int, kParts> fd_max{}, fd_min{};
    fd_min.fill(1 << 30);
    std::array<std::array<std::uint64_t, 4>, kParts> status{};
    const std::int64_t wall0 = rt::monotonic_now_ns();
    if (const std::string e = pipeline.start(); !e.empty()) {
      std::fprintf(stderr, "soak: pipeline start: %s\n", e.c_str());
      return 1;
    }
    firmware::PublishedPose p;
    hal::CanFrame frame;
    std::int64_t next_sample = 0;
    std::int64_t newest_t_ns = range.t0_ns;
    while (!pipeline.finished()) {
      while (publisher.pop_pose(p)) {
        newest_t_ns = p.t_ns;
        ++status[static_cast<std::size_t>(range.part_of(p.t_ns))][static_cast<std::size_t>(p.status)];
      }
      while (bus.pop_sent(frame)) {
      }
      const std::int64_t now = rt::monotonic_now_ns();
      if (now >= next_sample) {
        next_sample = now + 1'000'000'000;
        const auto k = static_cast<std::size_t>(range.part_of(newest_t_ns));
        const double r = rss_mb();
        const int n = open_fds();
        rss_max[k] = std::max(rss_max[k], r);
        rss_min[k] = std::min(rss_min[k], r);
        fd_max[k] = std::max(fd_max[k], n);
        fd_min[k] = std::min(fd_min[k], n);
      }
      rt::sleep_for_ns(2'000'000);
    }
    pipeline.stop();
    while (publisher.pop_pose(p)) ++status[static_cast<std::size_t>(range.part_of(p.t_ns))][static_cast<std::size_t>(p.status)];
    {
      const double r = rss_mb();
      const int n = open_fds();
      rss_max[kParts - 1] = std::max(rss_max[kParts - 1], r);
      fd_max[kParts - 1] = std::max(fd_max[kParts - 1], n);
      rss_min[kParts - 1] = std::min(rss_min[kParts - 1], r);
      fd_min[kParts - 1] = std::min(fd_min[kParts - 1], n);
    }
    const double wall_s = static_cast<double>(rt::monotonic_now_ns() - wall0) * 1e-9;
    loading.store(false);
    const firmware::SensorPipelineStats ps = pipeline.stats();
    const firmware::PosePublisherStats pub = publisher.stats();
    const auto vc_counters = vi.counters();

    std::printf("soak: %.0f s of data in %.0f s wall (%.1fx), speed %s, %d load threads; IMU in %llu, dropped %llu; "
                "frames in %llu, processed %llu, dropped %llu; epochs %llu; resets %llu; CAN frames %llu, failed %llu\n",
                span_s, wall_s, span_s / wall_s, args.speed == 0 ? "max" : std::to_string(args.speed).c_str(), args.load,
                static_cast<unsigned long long>(ps.imu_in), static_cast<unsigned long long>(ps.imu_dropped),
                static_cast<unsigned long long>(ps.frames_in), static_cast<unsigned long long>(ps.frames_processed),
                static_cast<unsigned long long>(ps.frames_dropped), static_cast<unsigned long long>(pub.epochs),
                static_cast<unsigned long long>(vc_counters.resets), static_cast<unsigned long long>(pub.can_frames_out),
                static_cast<unsigned long long>(pub.can_frames_failed));
    std::printf("| tenth | data s | RSS MB min-max | fds | IMU->pose us p50 / p99 / p99.9 / max | frame ms p50 / p99 / max | tracking %% |\n");
    std::printf("|---|---|---|---|---|---|---|\n");
    const double ps_[3] = {50.0, 99.0, 99.9};
    std::array<std::array<std::int64_t, 3>, kParts> imu_p{}, frame_p{};
    for (int k = 0; k < kParts; ++k) {
      const auto ku = static_cast<std::size_t>(k);
      timed_pub.imu_ns[ku].percentiles(ps_, imu_p[ku].data(), 3);
      timed_vi.frame_ns[ku].percentiles(ps_, frame_p[ku].data(), 3);
      std::uint64_t total = 0;
      for (std::uint64_t n : status[ku]) total += n;
      const double tracking = total ? 100.0 * static_cast<double>(status[ku][1]) / static_cast<double>(total) : 0.0;
      if (fd_max[ku] == 0) {  // no sample in this tenth (it took less than the 1 s sampling period)
        rss_min[ku] = rss_max[ku] = 0.0;
        fd_min[ku] = 0;
      }
      std::printf("| %d | %.0f-%.0f | %.2f-%.2f | %d-%d | %.1f / %.1f / %.1f / %.1f | %.2f / %.2f / %.2f | %.0f |\n", k + 1,
                  span_s * k / kParts, span_s * (k + 1) / kParts, rss_min[ku], rss_max[ku], fd_min[ku], fd_max[ku],
                  static_cast<double>(imu_p[ku][0]) * 1e-3, static_cast<double>(imu_p[ku][1]) * 1e-3,
                  static_cast<double>(imu_p[ku][2]) * 1e-3, static_cast<double>(timed_pub.imu_ns[ku].max()) * 1e-3,
                  static_cast<double>(frame_p[ku][0]) * 1e-6, static_cast<double>(frame_p[ku][1]) * 1e-6,
                  static_cast<double>(timed_vi.frame_ns[ku].max()) * 1e-6, tracking);
    }

    auto check = [&rc](bool ok, const std::string& what) {
      std::printf("soak: %s %s\n", ok ? "PASS" : "FAIL", what.c_str());
      if (!ok) rc = 1;
    };
    const double rss_after_warmup = *std::max_element(rss_max.begin() + 1, rss_max.end());
    char buf[256];
    std::snprintf(buf, sizeof buf, "RSS growth after warm-up %.3f MB (< 1 MB): end of tenth 1 %.2f MB, peak after %.2f MB",
                  rss_after_warmup - rss_max[0], rss_max[0], rss_after_warmup);
    check(rss_after_warmup - rss_max[0] < 1.0, buf);
    // The fewest open descriptors per tenth: the replay's loader has a PNG open now and then, a leak
    // raises the floor.
    int fd_after = 0;
    for (int k = 1; k < kParts; ++k) fd_after = std::max(fd_after, fd_max[static_cast<std::size_t>(k)] == 0 ? 0 : fd_min[static_cast<std::size_t>(k)]);
    std::snprintf(buf, sizeof buf, "open fds after warm-up: floor %d (tenth 1: %d-%d)", fd_after, fd_min[0], fd_max[0]);
    check(fd_after <= fd_min[0], buf);
    std::snprintf(buf, sizeof buf, "IMU samples dropped %llu (0)", static_cast<unsigned long long>(ps.imu_dropped));
    check(ps.imu_dropped == 0 && ps.imu_in == ds->imu().size(), buf);
    const auto flat = [](std::int64_t first, std::int64_t last, double slack_ns) {
      return static_cast<double>(last) <= 1.5 * static_cast<double>(first) + slack_ns;
    };
    const std::size_t a = 1, b = kParts - 1;
    std::snprintf(buf, sizeof buf, "IMU->pose latency flat: p50 %.1f -> %.1f us, p99 %.1f -> %.1f us (tenth 2 -> 10, <= 1.5x + 50 us)",
                  static_cast<double>(imu_p[a][0]) * 1e-3, static_cast<double>(imu_p[b][0]) * 1e-3,
                  static_cast<double>(imu_p[a][1]) * 1e-3, static_cast<double>(imu_p[b][1]) * 1e-3);
    if (args.speed == drivers::ReplayClockOptions::kMaxSpeed) {
      // At max speed the IMU runs up to max_imu_lead_ns ahead of the camera and waits in the rings:
      // the figure is the replay's queue, not the firmware's latency. Reported, asserted when paced.
      std::printf("soak: (not asserted at max speed) %s\n", buf);
    } else {
      check(flat(imu_p[a][0], imu_p[b][0], 50e3) && flat(imu_p[a][1], imu_p[b][1], 50e3), buf);
    }
    std::snprintf(buf, sizeof buf, "frame processing flat: p50 %.2f -> %.2f ms, p99 %.2f -> %.2f ms (tenth 2 -> 10, <= 1.5x + 2 ms)",
                  static_cast<double>(frame_p[a][0]) * 1e-6, static_cast<double>(frame_p[b][0]) * 1e-6,
                  static_cast<double>(frame_p[a][1]) * 1e-6, static_cast<double>(frame_p[b][1]) * 1e-6);
    check(flat(frame_p[a][0], frame_p[b][0], 2e6) && flat(frame_p[a][1], frame_p[b][1], 2e6), buf);
  }
  loading.store(false);
  for (std::thread& t : load) t.join();
  if (remove_dir) fs::remove_all(dir);
  return rc;
}
