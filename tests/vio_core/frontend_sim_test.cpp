// The front end on a vio-sim corridor run rendered in-process (exact ground-truth poses): tracked
// correspondences satisfy the true epipolar geometry, RANSAC's rejects are truly off it, and the
// number of tracks stays up.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <unordered_map>
#include <vector>

#include "vio/core/frontend/front_end.hpp"
#include "vio/tools/sim/simulator.hpp"

namespace vio::core {
namespace {

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  const auto k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

TEST(FrontEndSim, CorridorTracksObeyTheTrueEpipolarGeometry) {
  tools::SimulationConfig cfg = tools::default_simulation_config();
  cfg.profile = "corridor";
  cfg.duration_s = 4.0;  // 1 s at rest, then driving
  cfg.seed = 1;
  tools::Simulator sim(cfg);
  tools::MemoryDatasetSink sink;
  sim.run(sink);
  const CameraCalibration& calib = cfg.cameras.front();
  FrontEnd fe(FrontEndConfig{}, calib);
  const double f_px = calib.fx_px;

  std::vector<double> epi_px, outlier_epi_px;
  std::size_t frames = 0, min_tracked = 1000, klt = 0, inliers = 0;
  double max_baseline_m = 0.0;
  std::unordered_map<uint64_t, Eigen::Vector2d> prev_xy;
  Eigen::Isometry3d T_w_prev = Eigen::Isometry3d::Identity();
  for (const auto& fr : sink.frames) {
    if (fr.camera != 0) continue;
    const Eigen::Isometry3d T_w_c = sim.camera_pose(0, fr.t_ns);
    const Eigen::Isometry3d T_now_prev = T_w_c.inverse() * T_w_prev;
    // The exact rotation as the gyro prior (a calibrated, bias-corrected gyro gives it to ~1e-4 rad).
    const Eigen::Matrix3d R = frames == 0 ? Eigen::Matrix3d::Identity() : Eigen::Matrix3d(T_now_prev.linear());
    const TrackedFrame f = fe.process(fr.t_ns, fr.image, nullptr, R);
    if (frames > 0) {
      min_tracked = std::min(min_tracked, f.features.size());
      klt += f.stats.klt_tracked;
      inliers += f.stats.tracked;
      const Eigen::Vector3d t = T_now_prev.translation();
      max_baseline_m = std::max(max_baseline_m, t.norm());
      if (t.norm() > 1e-3) {  // the epipolar line is defined only with a baseline
        for (const auto& ft : f.features) {
          const auto it = prev_xy.find(ft.id);
          if (it == prev_xy.end()) continue;
          epi_px.push_back(epipolar_distance(R, t, it->second, ft.xy) * f_px);
        }
        for (const auto& [x0, x1] : fe.last_ransac_outliers()) {
          outlier_epi_px.push_back(epipolar_distance(R, t, x0, x1) * f_px);
        }
      }
    }
    prev_xy.clear();
    for (const auto& ft : f.features) prev_xy[ft.id] = ft.xy;
    T_w_prev = T_w_c;
    ++frames;
  }
  std::size_t outliers_off = 0;
  for (double e : outlier_epi_px) outliers_off += e > 0.5 ? 1U : 0U;
  std::printf(
      "vio-sim corridor %zu frames (max baseline %.3f m/frame): min features per frame %zu, RANSAC inliers %zu/%zu "
      "(%.2f %%)\n  true epipolar error of kept tracks: median %.3f px, 95 %% %.3f px, max %.3f px (n=%zu)\n"
      "  RANSAC rejects: %zu, true epipolar error median %.3f px, %zu of them > 0.5 px\n",
      frames, max_baseline_m, min_tracked, inliers, klt, 100.0 * static_cast<double>(inliers) / static_cast<double>(klt),
      quantile(epi_px, 0.5), quantile(epi_px, 0.95), quantile(epi_px, 1.0), epi_px.size(), outlier_epi_px.size(),
      quantile(outlier_epi_px, 0.5), outliers_off);
  ASSERT_GE(frames, 70U);
  ASSERT_GT(epi_px.size(), 1000U) << "the run should contain driving frames";
  EXPECT_GE(min_tracked, 80U);
  EXPECT_LT(quantile(epi_px, 0.5), 0.5);
  EXPECT_LT(quantile(epi_px, 0.95), 1.5);
  if (!outlier_epi_px.empty()) {
    EXPECT_GE(static_cast<double>(outliers_off), 0.7 * static_cast<double>(outlier_epi_px.size()));
  }
}

}  // namespace
}  // namespace vio::core
