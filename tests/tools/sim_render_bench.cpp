// Rendering speed of vio-sim (target: >= 50 frames/s of 752 x 480 on one core without motion blur).
#include <vector>

#include <benchmark/benchmark.h>

#include "vio/tools/sim/simulator.hpp"

namespace {

vio::tools::Simulator& simulator(const char* profile) {
  static vio::tools::Simulator* corridor = nullptr;
  static vio::tools::Simulator* handheld = nullptr;
  vio::tools::Simulator*& slot = (profile[0] == 'c') ? corridor : handheld;
  if (slot == nullptr) {
    vio::tools::SimulationConfig c = vio::tools::default_simulation_config();
    c.profile = profile;
    c.duration_s = 20.0;
    slot = new vio::tools::Simulator(c);  // lives for the whole benchmark run
  }
  return *slot;
}

void render(benchmark::State& state, const char* profile) {
  vio::tools::Simulator& sim = simulator(profile);
  vio::tools::CameraRenderer& r = sim.renderer(0);
  std::vector<float> radiance(r.pixel_count());
  const int subframes = static_cast<int>(state.range(0));
  int64_t t = sim.t_begin_ns() + 2'000'000'000;
  for (auto _ : state) {
    std::fill(radiance.begin(), radiance.end(), 0.0f);
    for (int k = 0; k < subframes; ++k) {
      r.accumulate(sim.camera_pose(0, t + k * 1'000'000), 1.0f / static_cast<float>(subframes), radiance);
    }
    benchmark::DoNotOptimize(radiance.data());
    t += 50'000'000;
    if (t > sim.t_end_ns() - 100'000'000) t = sim.t_begin_ns() + 2'000'000'000;
  }
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_RenderCorridor(benchmark::State& s) { render(s, "corridor"); }
void BM_RenderHandheld(benchmark::State& s) { render(s, "handheld"); }
BENCHMARK(BM_RenderCorridor)->Arg(1)->Arg(3)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderHandheld)->Arg(1)->Arg(3)->Unit(benchmark::kMillisecond);

void BM_Develop(benchmark::State& state) {
  vio::tools::CameraRenderer& r = simulator("corridor").renderer(0);
  const std::vector<float> radiance(r.pixel_count(), 0.4f);
  cv::Mat img;
  uint64_t seed = 1;
  for (auto _ : state) {
    r.develop(radiance, 1.0, seed++, img);
    benchmark::DoNotOptimize(img.data);
  }
}
BENCHMARK(BM_Develop)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
