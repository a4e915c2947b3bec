// Per-frame FrontEnd::process() time, mono and stereo, on two sequences:
//   * parked: the real 752x480 EuRoC V1_01 excerpt (95 frames; the MAV is parked, so nothing moves and
//     the cycle's wrap-around is a normal frame). Easy: tracks never die, detection hardly ever runs.
//   * moving: 10 s of EuRoC V1_02's real flight (from 20 s on, 45-100 deg and ~2 m per 2 s) rendered
//     by vio-sim at seed 1 (752x480, 20 Hz, stereo), with the gyro prior integrated from the simulated
//     (noisy) gyro as the firmware does. Tracks are lost and refilled all the time, so detection runs.
//     Each pass over the 200 frames starts a fresh FrontEnd (the wrap-around would be a jump).
// The argument is cv::setNumThreads(): 1 = single-threaded (what the firmware's one pinned RT thread
// should run), -1 = OpenCV's default pool (0 means sequential too, as 1, per OpenCV's documentation).
// Counters: median_ms, p99_ms (per-frame wall time; Google Benchmark's own time is the mean),
// cpu_median_ms, cpu_p99_ms (per-frame process CPU time, all threads: steadier than wall time on a
// loaded machine, and with cv_threads -1 it shows what OpenCV's pool costs in total), and the
// tracking quality of the first pass: features (mean per frame), tracked (mean tracks continued per
// frame), track_len (mean frames per track id over the pass, tracks cut by the pass end included),
// age (mean track_length of the features of a frame), stereo (mean cam1 matches per frame).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <string>
#include <unordered_map>
#include <vector>

#include <opencv2/core/utility.hpp>

#include "frontend_test_support.hpp"
#include "vio/core/frontend/front_end.hpp"
#include "vio/tools/sim/simulator.hpp"

namespace {

using namespace vio::core;

struct Sequence {
  std::vector<int64_t> t_ns;
  std::vector<cv::Mat> cam0, cam1;
  std::vector<Eigen::Matrix3d> R_c1_c0;  // prior into frame k (identity for k = 0)
  StereoRig rig;
  bool cycle = false;  // true: cycle the frames without a reset (nothing moves)
  std::string error;
};

const Sequence* parked() {
  static const Sequence s = [] {
    Sequence out;
    out.rig = test::euroc_rig();
    out.cycle = true;
    auto ds = test::open_euroc_micro();
    if (!ds || ds->camera_count() < 2) {
      out.error = "EuRoC excerpt ../shared/data/euroc_micro_v101 not found";
      return out;
    }
    const std::size_t n = std::min(ds->camera(0).frames().size(), ds->camera(1).frames().size());
    for (std::size_t k = 0; k < n; ++k) {
      out.t_ns.push_back(static_cast<int64_t>(k) * 50'000'000);
      out.cam0.push_back(ds->camera(0).load_image(k));
      out.cam1.push_back(ds->camera(1).load_image(k));
      out.R_c1_c0.push_back(Eigen::Matrix3d::Identity());
    }
    return out;
  }();
  return &s;
}

// Rendered once into a temp folder (EuRoC layout, `complete` written last) and reused by later runs:
// the render takes longer than the benchmark. Delete the folder after changing the simulator.
std::filesystem::path render_moving(std::string& error) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "vio_frontend_bench_v102_from_20s_10s_seed1";
  if (fs::exists(dir / "complete")) return dir;
  const fs::path source = fs::path(VIO_SHARED_DATA_DIR) / "groundtruth" / "euroc" / "V1_02_medium.txt";
  if (!fs::exists(source)) {
    error = "../shared/data/groundtruth/euroc/V1_02_medium.txt not found";
    return {};
  }
  fs::remove_all(dir);
  fs::create_directories(dir);
  // The flight from 20 s on (the first 4 s the MAV sits on the floor).
  const fs::path cut = dir / "V1_02_from_20s.txt";
  {
    std::ifstream in(source);
    std::ofstream o(cut);
    std::string line;
    double t_first = -1.0;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      const double t = std::stod(line.substr(0, line.find(' ')));
      if (t_first < 0.0) t_first = t;
      if (t >= t_first + 20.0) o << line << '\n';
    }
  }
  vio::tools::SimulationConfig cfg = vio::tools::default_simulation_config();
  cfg.trajectory = cut;
  cfg.duration_s = 10.0;
  cfg.seed = 1;
  cfg.stereo = true;
  vio::tools::Simulator sim(cfg);
  vio::tools::EurocDatasetSink sink(dir, cfg);
  sim.run(sink);
  sink.sync();
  std::ofstream(dir / "complete") << "vio-sim V1_02 20-30 s, seed 1, stereo\n";
  return dir;
}

const Sequence* moving() {
  static const Sequence s = [] {
    Sequence out;
    const std::filesystem::path dir = render_moving(out.error);
    if (!out.error.empty()) return out;
    const vio::drivers::EurocDataset ds = vio::drivers::EurocDataset::open(dir);
    if (ds.camera_count() < 2) {
      out.error = "the moving render in " + dir.string() + " has no cam1";
      return out;
    }
    const vio::tools::SimulationConfig sim = vio::tools::default_simulation_config();  // what rendered it
    out.rig = StereoRig{sim.cameras.at(0), sim.cameras.at(1)};
    const Eigen::Matrix3d R_i_c = out.rig.cam0.T_i_c.linear();
    const std::size_t n = std::min(ds.camera(0).frames().size(), ds.camera(1).frames().size());
    for (std::size_t k = 0; k < n; ++k) {
      const int64_t t_ns = ds.camera(0).frames()[k].t_ns;
      out.t_ns.push_back(t_ns);
      out.cam0.push_back(ds.camera(0).load_image(k));
      out.cam1.push_back(ds.camera(1).load_image(k));
      out.R_c1_c0.push_back(k == 0 ? Eigen::Matrix3d::Identity()
                                   : test::gyro_rotation_c_now_c_prev(ds.imu(), out.t_ns[k - 1], t_ns, R_i_c));
    }
    return out;
  }();
  return &s;
}

void run(benchmark::State& state, const Sequence* seq, bool stereo) {
  if (!seq->error.empty()) {
    state.SkipWithError(seq->error.c_str());
    return;
  }
  cv::setNumThreads(static_cast<int>(state.range(0)));
  const FrontEndConfig cfg0;
  const auto make = [&] { return stereo ? FrontEnd(cfg0, seq->rig) : FrontEnd(cfg0, seq->rig.cam0); };
  FrontEnd fe = make();
  TrackedFrame out;
  std::vector<double> ms, cpu_ms;
  ms.reserve(static_cast<std::size_t>(state.max_iterations));
  cpu_ms.reserve(static_cast<std::size_t>(state.max_iterations));
  const std::size_t n = seq->cam0.size();
  int64_t t_offset_ns = 0;
  std::size_t k = 0, pass = 0;
  // Quality over the first pass.
  std::size_t frames = 0, features = 0, tracked = 0, age_sum = 0, stereo_matched = 0;
  std::unordered_map<uint64_t, int> length_of;  // id -> frames observed
  for (auto _ : state) {
    const int64_t t_ns = seq->t_ns[k] + t_offset_ns;
    const std::clock_t c0 = std::clock();
    const auto t0 = std::chrono::steady_clock::now();
    fe.process(t_ns, seq->cam0[k], stereo ? &seq->cam1[k] : nullptr, seq->R_c1_c0[k], out);
    const auto t1 = std::chrono::steady_clock::now();
    const std::clock_t c1 = std::clock();
    cpu_ms.push_back(1e3 * static_cast<double>(c1 - c0) / CLOCKS_PER_SEC);
    benchmark::DoNotOptimize(out.features.data());
    ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    if (pass == 0) {
      ++frames;
      features += out.features.size();
      tracked += out.stats.tracked;
      stereo_matched += out.stats.stereo_matched;
      for (const TrackedFeature& f : out.features) {
        age_sum += static_cast<std::size_t>(f.track_length);
        length_of[f.id] = f.track_length;
      }
    }
    if (++k == n) {
      k = 0;
      ++pass;
      if (seq->cycle) {
        t_offset_ns += seq->t_ns.back() - seq->t_ns.front() + 50'000'000;
      } else {
        state.PauseTiming();
        fe = make();
        state.ResumeTiming();
      }
    }
  }
  std::sort(ms.begin(), ms.end());
  std::sort(cpu_ms.begin(), cpu_ms.end());
  const auto at = [](const std::vector<double>& v, double q) {
    return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
  };
  state.counters["median_ms"] = at(ms, 0.5);
  state.counters["p99_ms"] = at(ms, 0.99);
  state.counters["cpu_median_ms"] = at(cpu_ms, 0.5);
  state.counters["cpu_p99_ms"] = at(cpu_ms, 0.99);
  state.counters["features"] = static_cast<double>(features) / static_cast<double>(frames);
  if (stereo) state.counters["stereo"] = static_cast<double>(stereo_matched) / static_cast<double>(frames);
  state.counters["tracked"] = static_cast<double>(tracked) / static_cast<double>(frames);
  state.counters["age"] = static_cast<double>(age_sum) / static_cast<double>(std::max<std::size_t>(features, 1));
  double len_sum = 0.0;
  for (const auto& [id, len] : length_of) len_sum += len;
  state.counters["track_len"] = len_sum / static_cast<double>(std::max<std::size_t>(length_of.size(), 1));
  cv::setNumThreads(-1);
}

void BM_FrontEndMono(benchmark::State& s) { run(s, parked(), false); }
void BM_FrontEndStereo(benchmark::State& s) { run(s, parked(), true); }
void BM_FrontEndMonoMoving(benchmark::State& s) { run(s, moving(), false); }
void BM_FrontEndStereoMoving(benchmark::State& s) { run(s, moving(), true); }
BENCHMARK(BM_FrontEndMono)->ArgName("cv_threads")->Arg(1)->Arg(-1)->Unit(benchmark::kMillisecond)->Iterations(400);
BENCHMARK(BM_FrontEndStereo)->ArgName("cv_threads")->Arg(1)->Arg(-1)->Unit(benchmark::kMillisecond)->Iterations(400);
BENCHMARK(BM_FrontEndMonoMoving)->ArgName("cv_threads")->Arg(1)->Arg(0)->Arg(-1)->Unit(benchmark::kMillisecond)->Iterations(600);
BENCHMARK(BM_FrontEndStereoMoving)->ArgName("cv_threads")->Arg(1)->Arg(-1)->Unit(benchmark::kMillisecond)->Iterations(600);

}  // namespace

BENCHMARK_MAIN();
