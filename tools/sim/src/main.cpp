// vio-sim: writes a simulated EuRoC/ASL dataset with exact ground truth. See tools/sim/README.md.
#include <charconv>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>
#include <string_view>
#include <system_error>

#include "vio/tools/sim/simulator.hpp"

namespace {

constexpr std::string_view kUsage =
    "usage: vio-sim --out DIR [--trajectory FILE] [--profile corridor|yard|handheld] [--duration S]\n"
    "               [--seed N] [--stereo] [--config FILE] [--faults SPEC] [--downscale N]\n"
    "               [--wheel-can-log FILE [--wheel-scale S] [--wheel-noise MPS]]\n"
    "  --trajectory  TUM (t x y z qx qy qz qw) or EuRoC state csv; default: --profile corridor\n"
    "  --duration    seconds to simulate (default: the whole file, 60 s for a profile)\n"
    "  --downscale   cameras at 1/N of their resolution, the same lens (e.g. 4: 188x120 for EuRoC)\n"
    "  --faults      e.g. drop=0.1,dark=30-35,black=12-12.5,saturate=40-41,freeze=50-52,\n"
    "                imu_gap=20-20.1,jitter_ms=2,dup_ts=0.01,ooo_ts=0.01,jump_ts=0.001,imu_saturate=60-60.2,imu_stuck=70-75,\n"
    "                cam_gap=25-27,cam_time_offset_ms=20\n"
    "  --wheel-can-log  also write the robot's wheel odometry (VIO_WheelSpeed at 50 Hz: forward speed of\n"
    "                body z, yaw rate about body x) as a candump -l log on the dataset's clock, for\n"
    "                vio-firmware --can-in; --wheel-scale multiplies the speeds (a wheel-size error,\n"
    "                default 1), --wheel-noise is their 1-sigma noise in m/s (default 0.01)\n";

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

std::uintmax_t bytes_under(const std::filesystem::path& dir) {
  std::uintmax_t total = 0;
  std::error_code ec;
  for (auto it = std::filesystem::recursive_directory_iterator(dir, ec); !ec && it != std::filesystem::recursive_directory_iterator();
       it.increment(ec)) {
    if (it->is_regular_file(ec)) total += it->file_size(ec);
  }
  return total;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace vio::tools;
  try {
    SimulationConfig config = default_simulation_config();
    std::filesystem::path out;
    bool have_profile = false;
    std::string config_file;
    int downscale = 1;
    std::filesystem::path wheel_log;
    WheelOdometryConfig wheel;
    for (int i = 1; i < argc; ++i) {
      const std::string_view arg = argv[i];
      auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw UsageError(std::string(arg) + ": missing value");
        return argv[++i];
      };
      auto number = [&](std::string_view what) {
        const std::string v = value();
        double d = 0.0;
        const auto [p, ec] = std::from_chars(v.data(), v.data() + v.size(), d);
        if (ec != std::errc() || p != v.data() + v.size() || !std::isfinite(d)) {
          throw UsageError(std::string(what) + " '" + v + "': expected a number");
        }
        return d;
      };
      if (arg == "--out") out = value();
      else if (arg == "--trajectory") config.trajectory = std::filesystem::path(value());
      else if (arg == "--profile") { config.profile = value(); have_profile = true; }
      else if (arg == "--duration") {
        config.duration_s = number("--duration");
        if (!(config.duration_s > 0.0)) throw UsageError("--duration: expected a positive number of seconds");
      } else if (arg == "--seed") {
        const std::string v = value();
        uint64_t seed = 0;
        const auto [p, ec] = std::from_chars(v.data(), v.data() + v.size(), seed);
        if (ec != std::errc() || p != v.data() + v.size()) throw UsageError("--seed '" + v + "': expected a non-negative integer");
        config.seed = seed;
      } else if (arg == "--stereo") config.stereo = true;
      else if (arg == "--config") config_file = value();
      else if (arg == "--faults") config.faults = parse_fault_spec(value());
      else if (arg == "--downscale") {
        const double f = number("--downscale");
        if (!(f >= 1.0 && f <= 16.0 && f == std::floor(f))) throw UsageError("--downscale: expected an integer in 1..16");
        downscale = static_cast<int>(f);
      }
      else if (arg == "--wheel-can-log") wheel_log = value();
      else if (arg == "--wheel-scale") {
        wheel.scale = number("--wheel-scale");
        if (!(wheel.scale > 0.0)) throw UsageError("--wheel-scale: expected a positive factor");
      } else if (arg == "--wheel-noise") {
        wheel.speed_noise_mps = number("--wheel-noise");
        if (!(wheel.speed_noise_mps >= 0.0)) throw UsageError("--wheel-noise: expected a standard deviation >= 0 (m/s)");
      }
      else if (arg == "--help" || arg == "-h") { std::fputs(kUsage.data(), stdout); return 0; }
      else throw UsageError("unknown argument '" + std::string(arg) + "'");
    }
    if (out.empty()) throw UsageError("--out DIR is required");
    if (config.trajectory && have_profile) throw UsageError("--trajectory and --profile are exclusive");
    if (!config_file.empty()) apply_config_file(config_file, config);
    for (vio::core::CameraCalibration& cam : config.cameras) cam = downscaled_camera(cam, downscale);

    Simulator sim(config);
    std::printf("vio-sim: %s, %.1f s, %s, seed %llu, %zu boxes\n",
                config.trajectory ? config.trajectory->string().c_str() : config.profile.c_str(),
                static_cast<double>(sim.t_end_ns() - sim.t_begin_ns()) * 1e-9, config.stereo ? "stereo" : "mono",
                static_cast<unsigned long long>(config.seed), sim.scene().boxes.size());
    EurocDatasetSink sink(out, config);
    const SimulationStats st = sim.run(sink);
    sink.sync();
    if (!wheel_log.empty()) {
      const std::vector<WheelOdometrySample> w = sim.wheel_odometry(wheel);
      write_wheel_speed_candump(wheel_log, w, wheel);
      std::printf("wheel odometry: %zu VIO_WheelSpeed frames -> %s\n", w.size(), wheel_log.string().c_str());
    }
    const double mb = static_cast<double>(bytes_under(out)) / 1e6;
    std::printf("imu rows %zu, groundtruth rows %zu, frames written %zu (dropped instants %zu, cam_gap instants %zu)\n", st.imu_rows,
                st.groundtruth_rows, st.frames_written, st.frames_dropped, st.frames_gap);
    std::printf("render: %zu frames from %zu single-pose renders in %.2f s CPU -> %.1f frames/s, %.1f renders/s\n",
                st.rendered_frames, st.renders, st.render_s,
                st.render_s > 0 ? static_cast<double>(st.rendered_frames) / st.render_s : 0.0,
                st.render_s > 0 ? static_cast<double>(st.renders) / st.render_s : 0.0);
    std::printf("develop %.2f s, output (PNG + CSV) %.2f s, total %.2f s CPU (%.2f s wall); %.1f MB written to %s\n",
                st.develop_s, st.output_s, st.total_s, st.wall_s, mb, out.string().c_str());
    return 0;
  } catch (const UsageError& e) {
    std::fprintf(stderr, "vio-sim: %s\n%s", e.what(), kUsage.data());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vio-sim: error: %s\n", e.what());
    return 1;
  }
}
