// openvins_euroc_runner: OpenVINS (ov_msckf::VioManager, built ROS-free outside this checkout) fed a
// EuRoC/ASL dataset as vio-sim writes it, so the public estimator and ours see the same bytes.
//
//   openvins_euroc_runner --dataset DIR --config estimator_config.yaml --out est.tum
//                         [--mono] [--init-imu-thresh A] [--stats-out F.json] [--verbosity LEVEL]
//
// DIR holds mav0/imu0/data.csv, mav0/cam0/data.csv + data/*.png and optionally mav0/cam1 (ns
// timestamps). The config is an OpenVINS estimator yaml with its relative kalibr files (e.g.
// open_vins/config/euroc_mav/estimator_config.yaml: vio-sim renders EuRoC's cam0/cam1 calibration
// and the ADIS16448 noise densities, which that config's kalibr files carry).
//
// Output: one TUM line `t x y z qx qy qz qw` per camera update once OpenVINS has initialised:
// t in seconds on the IMU clock, p_w_i and the Hamilton quaternion q_w_i (IMU/body in world).
// OpenVINS keeps JPL q_GtoI and stamps its state on the camera clock (t_imu = t_cam + dt, its
// estimated camera-IMU offset), see ov_core/src/utils/quat_ops.h and ov_msckf/src/state/State.h.
//
// Timing: every camera feed is timed (wall, steady clock; CPU, the whole process's CPU clock over
// the call, since OpenVINS tracks the two cameras and runs OpenCV's pool on other threads). PNG
// decoding happens before the timed call, as vio-firmware's replay decodes outside the estimator.
//
// Exit status: 0 ok, 1 estimator error (exception), 2 bad arguments, 3 unreadable or malformed
// input, 4 OpenVINS never initialised, 5 an output could not be written.
#include <sys/resource.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <ctime>
#include <exception>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "core/VioManager.h"
#include "core/VioManagerOptions.h"
#include "state/State.h"
#include "types/IMU.h"
#include "types/Vec.h"
#include "utils/opencv_yaml_parse.h"
#include "utils/print.h"
#include "utils/quat_ops.h"
#include "utils/sensor_data.h"

namespace vio::tools {
namespace {

namespace fs = std::filesystem;

constexpr int kExitEstimator = 1;
constexpr int kExitUsage = 2;
constexpr int kExitInput = 3;
constexpr int kExitNoInit = 4;
constexpr int kExitOutput = 5;

// A failure that ends the run with a message and an exit status (never a crash on bad input).
struct RunError {
  int exit_code;
  std::string message;
};

struct ImuSample {
  int64_t t_ns;
  Eigen::Vector3d gyro_rps;
  Eigen::Vector3d accel_mps2;
};

struct Frame {
  int64_t t_ns;
  std::string file0;  // path of cam0's PNG
  std::string file1;  // path of cam1's PNG (stereo only)
};

struct Options {
  std::string dataset;
  std::string config;
  std::string out;
  std::string stats_out;
  std::string verbosity;  // empty: the config's
  std::optional<double> init_imu_thresh;  // empty: the config's
  bool mono = false;
};

constexpr const char* kUsage =
    "usage: openvins_euroc_runner --dataset DIR --config estimator_config.yaml --out est.tum\n"
    "                             [--mono] [--init-imu-thresh A] [--stats-out F.json] [--verbosity LEVEL]\n"
    "  --dataset DIR     EuRoC/ASL dataset (DIR/mav0/imu0, cam0[, cam1]; ns timestamps)\n"
    "  --config FILE     OpenVINS estimator config yaml (its kalibr files beside it)\n"
    "  --out F.tum       estimated IMU poses after each camera update (t x y z qx qy qz qw)\n"
    "  --mono            cam0 only (max_cameras 1, use_stereo false), also when cam1 exists\n"
    "  --init-imu-thresh A  replaces the config's init_imu_thresh (m/s^2): the accelerometer\n"
    "                    spread that the static initialiser takes as the take-off jerk\n"
    "  --stats-out F     per-frame timing and CPU as one JSON object\n"
    "  --verbosity L     OpenVINS print level: ALL DEBUG INFO WARNING ERROR SILENT\n";

Options parse_args(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    auto value = [&](std::string& dst) {
      if (i + 1 >= argc) throw RunError{kExitUsage, std::string(a) + " needs a value\n" + kUsage};
      dst = argv[++i];
    };
    if (a == "--dataset") {
      value(o.dataset);
    } else if (a == "--config") {
      value(o.config);
    } else if (a == "--out") {
      value(o.out);
    } else if (a == "--stats-out") {
      value(o.stats_out);
    } else if (a == "--verbosity") {
      value(o.verbosity);
    } else if (a == "--init-imu-thresh") {
      std::string v;
      value(v);
      double x = 0.0;
      const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), x);
      if (ec != std::errc() || end != v.data() + v.size() || !(x > 0.0)) {
        throw RunError{kExitUsage, "--init-imu-thresh: '" + v + "' is not a positive number (m/s^2)"};
      }
      o.init_imu_thresh = x;
    } else if (a == "--mono") {
      o.mono = true;
    } else if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      std::exit(0);
    } else {
      throw RunError{kExitUsage, "unknown argument '" + std::string(a) + "'\n" + kUsage};
    }
  }
  if (o.dataset.empty() || o.config.empty() || o.out.empty()) {
    throw RunError{kExitUsage, std::string("--dataset, --config and --out are required\n") + kUsage};
  }
  return o;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> split_commas(std::string_view line) {
  std::vector<std::string_view> out;
  size_t start = 0;
  for (;;) {
    const size_t comma = line.find(',', start);
    out.push_back(trim(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
    if (comma == std::string_view::npos) return out;
    start = comma + 1;
  }
}

std::string where(const fs::path& file, size_t line_no) { return file.string() + ":" + std::to_string(line_no); }

int64_t parse_ns(std::string_view s, const fs::path& file, size_t line_no) {
  int64_t v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size() || v < 0) {
    throw RunError{kExitInput, where(file, line_no) + ": timestamp '" + std::string(s) +
                                   "' is not a non-negative integer of nanoseconds"};
  }
  return v;
}

double parse_double(std::string_view s, const fs::path& file, size_t line_no, int column) {
  // std::from_chars for double is in libstdc++ 11+, locale independent.
  double v = 0.0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size() || !std::isfinite(v)) {
    throw RunError{kExitInput, where(file, line_no) + ": column " + std::to_string(column + 1) + " '" +
                                   std::string(s) + "' is not a finite number"};
  }
  return v;
}

// Calls fn(fields, line_no) for every data line of a EuRoC csv (comment lines start with '#').
template <class Fn>
void for_each_csv_row(const fs::path& file, Fn fn) {
  std::ifstream in(file);
  if (!in) throw RunError{kExitInput, file.string() + ": cannot open"};
  std::string line;
  size_t line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string_view t = trim(line);
    if (t.empty() || t.front() == '#') continue;
    fn(split_commas(t), line_no);
  }
}

std::vector<ImuSample> read_imu(const fs::path& file) {
  std::vector<ImuSample> out;
  for_each_csv_row(file, [&](const std::vector<std::string_view>& f, size_t line_no) {
    if (f.size() != 7) {
      throw RunError{kExitInput, where(file, line_no) + ": expected 7 fields (t_ns, w_xyz rad/s, a_xyz m/s^2), got " +
                                     std::to_string(f.size())};
    }
    ImuSample s{parse_ns(f[0], file, line_no), {}, {}};
    for (int k = 0; k < 3; ++k) {
      s.gyro_rps[k] = parse_double(f[static_cast<size_t>(1 + k)], file, line_no, 1 + k);
      s.accel_mps2[k] = parse_double(f[static_cast<size_t>(4 + k)], file, line_no, 4 + k);
    }
    if (!out.empty() && s.t_ns <= out.back().t_ns) {
      throw RunError{kExitInput, where(file, line_no) + ": timestamp " + std::to_string(s.t_ns) +
                                     " does not increase (previous " + std::to_string(out.back().t_ns) + ")"};
    }
    out.push_back(s);
  });
  if (out.size() < 2) throw RunError{kExitInput, file.string() + ": fewer than 2 IMU samples"};
  return out;
}

// (t_ns, png path) of one camera's data.csv, in increasing time.
std::vector<std::pair<int64_t, std::string>> read_camera(const fs::path& cam_dir) {
  const fs::path file = cam_dir / "data.csv";
  std::vector<std::pair<int64_t, std::string>> out;
  for_each_csv_row(file, [&](const std::vector<std::string_view>& f, size_t line_no) {
    if (f.size() != 2 || f[1].empty()) {
      throw RunError{kExitInput, where(file, line_no) + ": expected 2 fields (t_ns, filename), got " +
                                     std::to_string(f.size())};
    }
    const int64_t t_ns = parse_ns(f[0], file, line_no);
    if (!out.empty() && t_ns <= out.back().first) {
      throw RunError{kExitInput, where(file, line_no) + ": timestamp " + std::to_string(t_ns) +
                                     " does not increase (previous " + std::to_string(out.back().first) + ")"};
    }
    out.emplace_back(t_ns, (cam_dir / "data" / std::string(f[1])).string());
  });
  if (out.empty()) throw RunError{kExitInput, file.string() + ": no frames"};
  return out;
}

// cam0 frames, each with the cam1 frame of the same timestamp when stereo; cam0 frames without a
// cam1 partner are dropped in stereo (OpenVINS' stereo tracker needs both images at one time).
std::vector<Frame> pair_frames(const std::vector<std::pair<int64_t, std::string>>& cam0,
                               const std::vector<std::pair<int64_t, std::string>>* cam1, size_t& unpaired) {
  std::vector<Frame> out;
  unpaired = 0;
  size_t j = 0;
  for (const auto& [t_ns, file] : cam0) {
    if (cam1 == nullptr) {
      out.push_back({t_ns, file, {}});
      continue;
    }
    while (j < cam1->size() && (*cam1)[j].first < t_ns) ++j;
    if (j < cam1->size() && (*cam1)[j].first == t_ns) {
      out.push_back({t_ns, file, (*cam1)[j].second});
    } else {
      ++unpaired;
    }
  }
  return out;
}

cv::Mat load_gray(const std::string& file, int want_w, int want_h) {
  cv::Mat img = cv::imread(file, cv::IMREAD_GRAYSCALE);
  if (img.empty()) throw RunError{kExitInput, file + ": cannot read as an image"};
  if (img.cols != want_w || img.rows != want_h) {
    throw RunError{kExitInput, file + ": image is " + std::to_string(img.cols) + "x" + std::to_string(img.rows) +
                                   ", the config's calibration expects " + std::to_string(want_w) + "x" +
                                   std::to_string(want_h)};
  }
  return img;
}

double seconds(int64_t t_ns) { return static_cast<double>(t_ns) * 1e-9; }

double process_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

double rusage_cpu_s() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  auto tv = [](const timeval& t) { return static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_usec) * 1e-6; };
  return tv(ru.ru_utime) + tv(ru.ru_stime);
}

double peak_rss_mb() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return static_cast<double>(ru.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux
}

struct Percentiles {
  double p50 = 0.0;
  double p99 = 0.0;
  double max = 0.0;
  double mean = 0.0;
};

// Nearest-rank percentiles of v (copied: the caller keeps its order).
std::optional<Percentiles> percentiles(std::vector<double> v) {
  if (v.empty()) return std::nullopt;
  std::sort(v.begin(), v.end());
  auto rank = [&](double p) {
    const auto k = static_cast<size_t>(std::ceil(p * static_cast<double>(v.size())));
    return v[std::clamp<size_t>(k, 1, v.size()) - 1];
  };
  double sum = 0.0;
  for (double x : v) sum += x;
  return Percentiles{rank(0.50), rank(0.99), v.back(), sum / static_cast<double>(v.size())};
}

std::string json_percentiles(const std::optional<Percentiles>& p) {
  if (!p) return "null";
  char buf[160];
  std::snprintf(buf, sizeof buf, "{\"p50\": %.4f, \"p99\": %.4f, \"max\": %.4f, \"mean\": %.4f}", p->p50, p->p99,
                p->max, p->mean);
  return buf;
}

// The estimator's IMU pose as a TUM line: t on the IMU clock, p_w_i, Hamilton q_w_i (x y z w).
void write_pose(std::FILE* out, ov_msckf::State& state) {
  const double dt_cam_to_imu_s = state._calib_dt_CAMtoIMU->value()(0);
  // JPL q_GtoI gives R_GtoI (Trawny & Roumeliotis 2005, eq. 62); the world-from-body rotation is its
  // transpose, expressed here as a Hamilton quaternion.
  const Eigen::Matrix3d R_w_i = ov_core::quat_2_Rot(state._imu->quat()).transpose();
  const Eigen::Quaterniond q_w_i(R_w_i);
  const Eigen::Vector3d p_w_i = state._imu->pos();
  std::fprintf(out, "%.9f %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n", state._timestamp + dt_cam_to_imu_s, p_w_i.x(),
               p_w_i.y(), p_w_i.z(), q_w_i.x(), q_w_i.y(), q_w_i.z(), q_w_i.w());
}

int run(const Options& opt) {
  const auto wall_start = std::chrono::steady_clock::now();
  const fs::path mav0 = fs::path(opt.dataset) / "mav0";
  if (!fs::is_directory(mav0)) throw RunError{kExitInput, mav0.string() + ": not a directory (--dataset DIR holds mav0/)"};

  // OpenVINS resolves relative_config_* beside the config, by the text before its last '/'.
  std::error_code ec;
  const fs::path config = fs::absolute(opt.config, ec);
  if (ec || !fs::is_regular_file(config)) throw RunError{kExitInput, opt.config + ": config file not found"};
  {
    cv::FileStorage fsr(config.string(), cv::FileStorage::READ);
    if (!fsr.isOpened()) throw RunError{kExitInput, config.string() + ": not a readable OpenCV yaml"};
    for (const char* key : {"relative_config_imu", "relative_config_imucam"}) {
      const cv::FileNode n = fsr[key];
      if (n.empty() || !n.isString()) throw RunError{kExitInput, config.string() + ": '" + key + "' missing (a file name)"};
      const fs::path ext = config.parent_path() / std::string(n);
      if (!fs::is_regular_file(ext)) {
        throw RunError{kExitInput, config.string() + ": " + key + " names " + ext.string() + ", which does not exist"};
      }
    }
  }

  auto parser = std::make_shared<ov_core::YamlParser>(config.string());
  std::string verbosity = "INFO";
  parser->parse_config("verbosity", verbosity, false);
  if (!opt.verbosity.empty()) verbosity = opt.verbosity;
  ov_core::Printer::setPrintLevel(verbosity);

  ov_msckf::VioManagerOptions params;
  params.print_and_load(parser);
  if (!parser->successful()) {
    throw RunError{kExitInput, config.string() + ": OpenVINS could not read every parameter (see its messages above)"};
  }
  params.use_multi_threading_subs = false;  // we feed from one thread, in time order
  if (opt.init_imu_thresh) params.init_options.init_imu_thresh = *opt.init_imu_thresh;
  if (params.state_options.num_cameras > 2) {
    throw RunError{kExitInput, config.string() + ": max_cameras " + std::to_string(params.state_options.num_cameras) +
                                   "; this runner feeds cam0 and at most cam1"};
  }
  if (opt.mono && params.state_options.num_cameras > 1) {
    // --mono: the config's cam0 only; the estimator, tracker and initialiser all size by these.
    params.state_options.num_cameras = 1;
    params.use_stereo = false;
    params.camera_intrinsics.erase(1);
    params.camera_extrinsics.erase(1);
    params.masks.erase(1);
    params.init_options.num_cameras = 1;
    params.init_options.use_stereo = false;
    params.init_options.camera_intrinsics.erase(1);
    params.init_options.camera_extrinsics.erase(1);
  }
  const bool stereo = params.state_options.num_cameras == 2;
  if (stereo && !fs::is_regular_file(mav0 / "cam1" / "data.csv")) {
    throw RunError{kExitInput, (mav0 / "cam1" / "data.csv").string() +
                                   ": missing, and the config has max_cameras 2 (use --mono for cam0 only)"};
  }
  const int cam_w = params.camera_intrinsics.at(0)->w();
  const int cam_h = params.camera_intrinsics.at(0)->h();

  const std::vector<ImuSample> imu = read_imu(mav0 / "imu0" / "data.csv");
  const auto cam0 = read_camera(mav0 / "cam0");
  std::vector<std::pair<int64_t, std::string>> cam1;
  if (stereo) cam1 = read_camera(mav0 / "cam1");
  size_t unpaired = 0;
  const std::vector<Frame> frames = pair_frames(cam0, stereo ? &cam1 : nullptr, unpaired);
  if (frames.empty()) throw RunError{kExitInput, opt.dataset + ": no cam0 frame has a cam1 frame of the same time"};

  std::FILE* out = std::fopen(opt.out.c_str(), "w");
  if (out == nullptr) throw RunError{kExitOutput, opt.out + ": cannot open for writing"};
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> out_guard(out, &std::fclose);

  ov_msckf::VioManager sys(params);
  const cv::Mat no_mask = cv::Mat::zeros(cam_h, cam_w, CV_8UC1);

  std::vector<double> wall_ms_all, cpu_ms_all, wall_ms_upd, cpu_ms_upd;
  wall_ms_all.reserve(frames.size());
  cpu_ms_all.reserve(frames.size());
  size_t next_imu = 0;
  size_t frames_fed = 0;
  size_t poses = 0;
  double last_written_t = -1.0;
  std::optional<double> init_t_s;  // data time of the first pose, from the first frame
  const double cpu_setup_s = rusage_cpu_s();

  for (const Frame& f : frames) {
    // As OpenVINS' own ROS front end does: hand over an image only once IMU data past its time (on
    // the IMU clock, t_imu = t_cam + dt) has arrived, so propagation to the image never extrapolates.
    const double t_cam_s = seconds(f.t_ns);
    const double dt_s = sys.get_state()->_calib_dt_CAMtoIMU->value()(0);
    bool past = next_imu > 0 && seconds(imu[next_imu - 1].t_ns) - dt_s > t_cam_s;
    while (!past && next_imu < imu.size()) {
      const ImuSample& s = imu[next_imu++];
      sys.feed_measurement_imu(ov_core::ImuData{seconds(s.t_ns), s.gyro_rps, s.accel_mps2});
      past = seconds(s.t_ns) - dt_s > t_cam_s;
    }
    if (!past) break;  // the IMU ends before this frame: nothing left to propagate with

    ov_core::CameraData msg;
    msg.timestamp = t_cam_s;
    msg.sensor_ids.push_back(0);
    msg.images.push_back(load_gray(f.file0, cam_w, cam_h));
    msg.masks.push_back(no_mask);
    if (stereo) {
      msg.sensor_ids.push_back(1);
      msg.images.push_back(load_gray(f.file1, cam_w, cam_h));
      msg.masks.push_back(no_mask);
    }
    const bool was_initialized = sys.initialized();
    const double cpu0 = process_cpu_s();
    const auto t0 = std::chrono::steady_clock::now();
    sys.feed_measurement_camera(msg);
    const double wall_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    const double cpu_ms = (process_cpu_s() - cpu0) * 1e3;
    ++frames_fed;
    wall_ms_all.push_back(wall_ms);
    cpu_ms_all.push_back(cpu_ms);
    if (was_initialized) {
      wall_ms_upd.push_back(wall_ms);
      cpu_ms_upd.push_back(cpu_ms);
    }

    if (sys.initialized()) {
      ov_msckf::State& state = *sys.get_state();
      if (state._timestamp > last_written_t) {  // a frame that moved the state on (not a skipped one)
        write_pose(out, state);
        last_written_t = state._timestamp;
        ++poses;
        if (!init_t_s) init_t_s = state._timestamp - seconds(frames.front().t_ns);
      }
    }
  }
  if (std::fflush(out) != 0 || std::ferror(out)) throw RunError{kExitOutput, opt.out + ": write failed"};

  const double cpu_total_s = rusage_cpu_s();
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  const int64_t t_first = std::min(imu.front().t_ns, frames.front().t_ns);
  const int64_t t_last = std::max(imu.back().t_ns, frames.back().t_ns);
  const double span_s = seconds(t_last - t_first);
  const auto upd_wall = percentiles(wall_ms_upd), upd_cpu = percentiles(cpu_ms_upd);
  const auto all_wall = percentiles(wall_ms_all), all_cpu = percentiles(cpu_ms_all);

  std::printf("openvins_euroc_runner: %s, %s, %zu frames fed (%zu unpaired cam0 frames dropped), %zu poses\n",
              opt.dataset.c_str(), stereo ? "stereo" : "mono", frames_fed, unpaired, poses);
  if (init_t_s) {
    std::printf("  initialised %.2f s after the first frame\n", *init_t_s);
  } else {
    std::printf("  NEVER INITIALISED (no pose written)\n");
  }
  if (upd_wall && upd_cpu) {
    std::printf("  per-frame update after init: wall median %.2f ms, p99 %.2f ms; CPU median %.2f ms, p99 %.2f ms (%zu frames)\n",
                upd_wall->p50, upd_wall->p99, upd_cpu->p50, upd_cpu->p99, wall_ms_upd.size());
  }
  std::printf("  CPU total %.1f s (setup %.1f s) over %.1f s of data: %.3f x real time; wall %.1f s; peak RSS %.0f MB\n",
              cpu_total_s, cpu_setup_s, span_s, span_s > 0 ? cpu_total_s / span_s : 0.0, wall_s, peak_rss_mb());

  if (!opt.stats_out.empty()) {
    std::FILE* js = std::fopen(opt.stats_out.c_str(), "w");
    if (js == nullptr) throw RunError{kExitOutput, opt.stats_out + ": cannot open for writing"};
    std::unique_ptr<std::FILE, int (*)(std::FILE*)> js_guard(js, &std::fclose);
    std::fprintf(js,
                 "{\"estimator\": \"openvins\", \"mode\": \"%s\", \"init_imu_thresh\": %.4g, \"frames_fed\": %zu, \"frames_unpaired\": %zu,"
                 " \"poses\": %zu, \"initialised\": %s, \"init_time_s\": %s,\n"
                 " \"update_wall_ms\": %s,\n \"update_cpu_ms\": %s,\n"
                 " \"frame_wall_ms\": %s,\n \"frame_cpu_ms\": %s,\n"
                 " \"cpu_s\": %.3f, \"data_span_s\": %.3f, \"cpu_ratio\": %.4f, \"wall_s\": %.3f, \"peak_rss_mb\": %.1f}\n",
                 stereo ? "stereo" : "mono", params.init_options.init_imu_thresh, frames_fed, unpaired, poses, init_t_s ? "true" : "false",
                 init_t_s ? std::to_string(*init_t_s).c_str() : "null", json_percentiles(upd_wall).c_str(),
                 json_percentiles(upd_cpu).c_str(), json_percentiles(all_wall).c_str(),
                 json_percentiles(all_cpu).c_str(), cpu_total_s, span_s, span_s > 0 ? cpu_total_s / span_s : 0.0,
                 wall_s, peak_rss_mb());
    if (std::fflush(js) != 0 || std::ferror(js)) throw RunError{kExitOutput, opt.stats_out + ": write failed"};
  }
  return init_t_s ? 0 : kExitNoInit;
}

}  // namespace
}  // namespace vio::tools

int main(int argc, char** argv) {
  using vio::tools::RunError;
  try {
    return vio::tools::run(vio::tools::parse_args(argc, argv));
  } catch (const RunError& e) {
    std::fprintf(stderr, "openvins_euroc_runner: %s\n", e.message.c_str());
    return e.exit_code;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "openvins_euroc_runner: OpenVINS failed: %s\n", e.what());
    return vio::tools::kExitEstimator;
  }
}
