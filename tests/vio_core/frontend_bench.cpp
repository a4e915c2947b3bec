// Per-frame FrontEnd::process() time on the real 752x480 EuRoC V1_01 excerpt, mono and stereo. Each
// iteration is one frame (the 95 frames cycle; the MAV is parked so the wrap-around is a normal frame).
// Reports the median per-frame wall time as counter median_ms (Google Benchmark's own time is the mean).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <vector>

#include "frontend_test_support.hpp"
#include "vio/core/frontend/front_end.hpp"

namespace {

using namespace vio::core;

struct Frames {
  std::vector<cv::Mat> cam0, cam1;
};

const Frames* frames() {
  static const Frames f = [] {
    Frames out;
    auto ds = test::open_euroc_micro();
    if (!ds || ds->camera_count() < 2) return out;
    const std::size_t n = std::min(ds->camera(0).frames().size(), ds->camera(1).frames().size());
    for (std::size_t k = 0; k < n; ++k) {
      out.cam0.push_back(ds->camera(0).load_image(k));
      out.cam1.push_back(ds->camera(1).load_image(k));
    }
    return out;
  }();
  return &f;
}

void run(benchmark::State& state, bool stereo) {
  const Frames* f = frames();
  if (f->cam0.empty()) {
    state.SkipWithError("EuRoC excerpt ../shared/data/euroc_micro_v101 not found");
    return;
  }
  const StereoRig rig = test::euroc_rig();
  FrontEnd fe = stereo ? FrontEnd(FrontEndConfig{}, rig) : FrontEnd(FrontEndConfig{}, rig.cam0);
  TrackedFrame out;
  std::vector<double> ms;
  int64_t t_ns = 0;
  std::size_t k = 0, features = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    fe.process(t_ns, f->cam0[k], stereo ? &f->cam1[k] : nullptr, Eigen::Matrix3d::Identity(), out);
    const auto t1 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(out.features.data());
    ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    features += out.features.size();
    t_ns += 50'000'000;
    k = (k + 1) % f->cam0.size();
  }
  std::sort(ms.begin(), ms.end());
  state.counters["median_ms"] = ms[ms.size() / 2];
  state.counters["features"] = static_cast<double>(features) / static_cast<double>(ms.size());
}

void BM_FrontEndMono(benchmark::State& s) { run(s, false); }
void BM_FrontEndStereo(benchmark::State& s) { run(s, true); }
BENCHMARK(BM_FrontEndMono)->Unit(benchmark::kMillisecond)->Iterations(400);
BENCHMARK(BM_FrontEndStereo)->Unit(benchmark::kMillisecond)->Iterations(400);

}  // namespace

BENCHMARK_MAIN();
