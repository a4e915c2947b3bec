// Cost of one smoother update (solve, marginalisation or frame drop, covariance) in steady state on
// the synthetic scenario, mono and stereo, with the default window of 10 keyframes. Each iteration
// replays one 50 ms camera period: 10 IMU samples and one frame, inputs made beforehand. Besides the
// mean, the counters give the median, 99th percentile and maximum of one update's process CPU time
// (std::clock; wall time on a shared machine says more about the neighbours than about the update).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <ctime>
#include <vector>

#include "estimator_scenario.hpp"
#include "vio/core/estimator/sliding_window_smoother.hpp"

namespace vio::core {
namespace {

void smoother_update(benchmark::State& state, bool stereo) {
  test::ScenarioOptions o;
  o.stereo = stereo;
  test::Scenario sc(o);
  const int64_t t0 = 1'000'000'000, dt_imu = 5'000'000, dt_cam = 50'000'000;
  const int64_t t_warm = t0 + 3'000'000'000, t_end = t0 + 23'000'000'000;
  std::vector<ImuMeasurement> imu;
  std::vector<TrackedFrame> frames;
  for (int64_t t = t0 - 100'000'000; t <= t_end; t += dt_imu) {
    imu.push_back(sc.imu(t));
    if (t > t0 && (t - t0) % dt_cam == 0) frames.push_back(sc.frame(t));
  }
  SlidingWindowSmoother sm(SmootherConfig{}, sc.noise(), sc.cam0(), stereo ? &sc.cam1() : nullptr);
  std::size_t i = 0, f = 0;
  auto step = [&] {  // up to and including the next frame
    for (; i < imu.size(); ++i) {
      sm.add_imu(imu[i]);
      if (imu[i].t_ns == t0) sm.initialize(sc.truth(t0), test::scenario_initial_covariance());
      if (f < frames.size() && frames[f].t_ns == imu[i].t_ns) {
        const SmootherUpdate u = sm.add_frame(frames[f++]);
        ++i;
        return u;
      }
    }
    return SmootherUpdate{};
  };
  while (f < frames.size() && frames[f].t_ns < t_warm) step();
  double iterations = 0.0, landmarks = 0.0, n = 0.0;
  std::vector<double> cpu_ms;
  cpu_ms.reserve(frames.size());
  for (auto _ : state) {
    if (f >= frames.size()) {
      state.SkipWithError("scenario exhausted; lower --benchmark_min_time");
      break;
    }
    const std::clock_t c0 = std::clock();
    const SmootherUpdate u = step();
    cpu_ms.push_back(1e3 * static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC);
    iterations += u.iterations;
    landmarks += u.active_landmarks;
    n += 1.0;
  }
  state.counters["iterations"] = iterations / n;
  state.counters["landmarks"] = landmarks / n;
  if (!cpu_ms.empty()) {
    std::sort(cpu_ms.begin(), cpu_ms.end());
    auto at = [&](double q) { return cpu_ms[static_cast<std::size_t>(q * static_cast<double>(cpu_ms.size() - 1))]; };
    state.counters["cpu_p50_ms"] = at(0.5);
    state.counters["cpu_p99_ms"] = at(0.99);
    state.counters["cpu_max_ms"] = cpu_ms.back();
  }
}

void BM_SmootherUpdateMono(benchmark::State& s) { smoother_update(s, false); }
void BM_SmootherUpdateStereo(benchmark::State& s) { smoother_update(s, true); }
BENCHMARK(BM_SmootherUpdateMono)->Unit(benchmark::kMillisecond)->Iterations(300);
BENCHMARK(BM_SmootherUpdateStereo)->Unit(benchmark::kMillisecond)->Iterations(300);

}  // namespace
}  // namespace vio::core

BENCHMARK_MAIN();
