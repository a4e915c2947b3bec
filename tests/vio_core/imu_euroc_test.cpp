// vio_core_imu on real EuRoC data (../shared/data, see its README.md):
//  * V1_02_medium (kimera_online_alignment/real_data): preintegrate the real IMU between pairs of
//    ground-truth epochs with the ground-truth biases and judge the prediction of x_j with the
//    propagated covariance;
//  * V1_01_easy (euroc_micro_v101): the parked MAV before take-off initialises the state, roll and
//    pitch are compared with ground truth, and the IMU-only propagation from it is measured.
// EuRoC imu0 has T_BS = identity (both sensor.yaml files), so ground truth of the body B is of i.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <vector>

#include <Eigen/Cholesky>

#include "euroc_imu_noise.hpp"
#include "imu_test_data.hpp"
#include "vio/core/imu/imu_preintegrator.hpp"
#include "vio/core/imu/imu_propagator.hpp"
#include "vio/core/imu/so3.hpp"
#include "vio/core/imu/static_initializer.hpp"
#include "vio/core/imu/tilt.hpp"

namespace vio::core {
namespace {

using imu_test::GroundTruthState;
namespace fs = std::filesystem;

constexpr double kRadToDeg = 180.0 / M_PI;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

double chi2(const Eigen::VectorXd& r, const Eigen::MatrixXd& P) { return r.dot(P.ldlt().solve(r)); }

struct PairStats {
  std::size_t pairs = 0;
  double chi2_dof_median = 0.0;  // r^T P^-1 r / 9 over all pairs
  double chi2_dof_p90 = 0.0;
  double rot_chi2_dof_median = 0.0;
  double vel_chi2_dof_median = 0.0;
  double pos_chi2_dof_median = 0.0;
  double rot_err_deg_median = 0.0;
  double rot_err_deg_max = 0.0;
  double vel_err_mps_median = 0.0;
  double pos_err_mm_median = 0.0;
};

// Preintegrates between ground-truth epochs t_i and t_i + gap (a start every 0.1 s) with the
// ground-truth bias at t_i (or zero bias) and compares the prediction with ground truth at t_j.
PairStats evaluate_pairs(const std::vector<ImuMeasurement>& imu, const std::vector<GroundTruthState>& gt,
                         const ImuNoise& noise, int64_t gap_ns, bool use_gt_bias) {
  std::vector<double> c9, crot, cvel, cpos, rot_deg, vel, pos_mm;
  ImuPreintegrator pre(noise);
  for (std::size_t i = 0; i < gt.size(); i += 4) {
    const GroundTruthState& gi = gt[i];
    const auto jt = std::lower_bound(gt.begin(), gt.end(), gi.state.t_ns + gap_ns,
                                     [](const GroundTruthState& g, int64_t t) { return g.state.t_ns < t; });
    if (jt == gt.end() || jt->state.t_ns != gi.state.t_ns + gap_ns) continue;
    if (gi.state.t_ns < imu.front().t_ns || jt->state.t_ns > imu.back().t_ns) continue;
    const ImuBias bias = use_gt_bias ? gi.bias : ImuBias{};
    pre.reset(gi.state.t_ns, jt->state.t_ns, bias);
    auto it = std::upper_bound(imu.begin(), imu.end(), gi.state.t_ns,
                               [](int64_t t, const ImuMeasurement& m) { return t < m.t_ns; });
    --it;  // the sample at or before t_i
    for (; it != imu.end() && !pre.complete(); ++it) pre.add(*it);
    EXPECT_TRUE(pre.complete());
    const Vector9d r = pre.residual(gi.state, jt->state, bias);
    const Matrix9d& P = pre.covariance();
    c9.push_back(chi2(r, P) / 9.0);
    crot.push_back(chi2(r.segment<3>(kRot), P.block<3, 3>(kRot, kRot)) / 3.0);
    cvel.push_back(chi2(r.segment<3>(kVel), P.block<3, 3>(kVel, kVel)) / 3.0);
    cpos.push_back(chi2(r.segment<3>(kPos), P.block<3, 3>(kPos, kPos)) / 3.0);
    rot_deg.push_back(r.segment<3>(kRot).norm() * kRadToDeg);
    vel.push_back(r.segment<3>(kVel).norm());
    pos_mm.push_back(r.segment<3>(kPos).norm() * 1e3);
  }
  PairStats s;
  s.pairs = c9.size();
  if (s.pairs == 0) return s;
  s.chi2_dof_median = median(c9);
  s.chi2_dof_p90 = percentile(c9, 0.9);
  s.rot_chi2_dof_median = median(crot);
  s.vel_chi2_dof_median = median(cvel);
  s.pos_chi2_dof_median = median(cpos);
  s.rot_err_deg_median = median(rot_deg);
  s.rot_err_deg_max = *std::max_element(rot_deg.begin(), rot_deg.end());
  s.vel_err_mps_median = median(vel);
  s.pos_err_mm_median = median(pos_mm);
  return s;
}

void print_stats(const char* label, int64_t gap_ns, const PairStats& s) {
  std::printf("%-10s %5.2f %4zu %8.2f %8.2f %8.2f %8.2f %8.2f %8.4f %8.4f %8.4f %8.3f\n", label,
              static_cast<double>(gap_ns) * 1e-9, s.pairs, s.chi2_dof_median, s.chi2_dof_p90,
              s.rot_chi2_dof_median, s.vel_chi2_dof_median, s.pos_chi2_dof_median,
              s.rot_err_deg_median, s.rot_err_deg_max, s.vel_err_mps_median, s.pos_err_mm_median);
}

// What is asserted, and why.
//  * With the datasheet densities of sensor.yaml the prediction errors are 4-10x their predicted
//    sigma (printed, median chi^2/DoF ~20 at 0.1 s to ~100 at 1 s): the white-noise model leaves out
//    the ADIS16448's scale / misalignment errors, vibration, the ground truth's own errors (mm, and
//    its world z is ~0.18 deg off gravity: the mean velocity residual is 0.03 m/s^2 horizontal) and
//    the error of its bias estimate. That is why VIO systems inflate the densities (VINS-Mono's
//    EuRoC config: gyro x24, accel x40; Kalibr advises inflating for unmodelled effects).
//  * With both densities inflated x kNoiseInflation = 7 the covariance is consistent: the median
//    chi^2/DoF lies in [0.25, 4] for every interval 0.1 .. 1 s (measured ~0.4 .. 2.0; it rises with
//    the interval because the unmodelled errors are not white). This fails if the covariance
//    propagation is wrong in shape or scale by more than ~2x in sigma, or the prediction is biased.
//  * Rotation: median error < 0.1 deg and max < 0.5 deg for every interval (measured 0.015 deg at
//    0.1 s, 0.075 deg at 1 s).
//  * Negative control: the same test with zero bias instead of the ground-truth bias must fail the
//    chi^2 band by far (EuRoC's gyro bias is 0.08 rad/s).
constexpr double kNoiseInflation = 7.0;

TEST(ImuEuroc, PreintegrationConsistentWithV102GroundTruth) {
  const fs::path dir = imu_test::shared_data_dir() / "kimera_online_alignment/real_data/mav0";
  if (!fs::exists(dir / "imu0/data.csv") || !fs::exists(dir / "gt0/data.csv")) {
    GTEST_SKIP() << "reference data not found at " << dir
                 << " (expected ../shared/data beside the source tree)";
  }
  const std::vector<ImuMeasurement> imu = imu_test::read_euroc_imu(dir / "imu0/data.csv");
  const std::vector<GroundTruthState> gt = imu_test::read_euroc_ground_truth(dir / "gt0/data.csv");
  ASSERT_EQ(imu.size(), 7999U);  // 8000 lines with the header
  ASSERT_EQ(gt.size(), 3340U);

  const ImuNoise datasheet = test::euroc_imu_noise();
  ImuNoise inflated = datasheet;
  inflated.gyro_noise_density *= kNoiseInflation;
  inflated.accel_noise_density *= kNoiseInflation;
  std::printf("%-10s %5s %4s %8s %8s %8s %8s %8s %8s %8s %8s %8s\n", "noise", "dt_s", "n",
              "chi2/9", "p90", "rot/3", "vel/3", "pos/3", "rot_deg", "rot_max", "v_mps", "p_mm");
  for (const int64_t gap_ns : {100'000'000LL, 250'000'000LL, 500'000'000LL, 1'000'000'000LL}) {
    const PairStats d = evaluate_pairs(imu, gt, datasheet, gap_ns, true);
    const PairStats s = evaluate_pairs(imu, gt, inflated, gap_ns, true);
    print_stats("datasheet", gap_ns, d);
    print_stats("x7", gap_ns, s);
    ASSERT_GT(s.pairs, 300U);
    EXPECT_GT(s.chi2_dof_median, 0.25) << "gap " << gap_ns;
    EXPECT_LT(s.chi2_dof_median, 4.0) << "gap " << gap_ns;
    EXPECT_LT(s.rot_err_deg_median, 0.1) << "gap " << gap_ns;
    EXPECT_LT(s.rot_err_deg_max, 0.5) << "gap " << gap_ns;
  }
  const PairStats no_bias = evaluate_pairs(imu, gt, inflated, 1'000'000'000LL, false);
  print_stats("x7,b=0", 1'000'000'000LL, no_bias);
  EXPECT_GT(no_bias.chi2_dof_median, 40.0);
}

// The parked MAV at the start of V1_01_easy (propellers idling: accel-norm std 0.15-0.3 m/s^2).
TEST(ImuEuroc, StaticInitializationAndDriftOnParkedV101) {
  const fs::path data = imu_test::shared_data_dir();
  const fs::path imu_file = data / "euroc_micro_v101/mav0/imu0/data.csv";
  const fs::path gt_file = data / "groundtruth/euroc/V1_01_easy.csv";
  if (!fs::exists(imu_file) || !fs::exists(gt_file)) {
    GTEST_SKIP() << "reference data not found under " << data
                 << " (expected ../shared/data beside the source tree)";
  }
  constexpr int64_t kFirstImageNs = 1403715273262142976;
  constexpr int64_t kLastImageNs = 1403715277962142976;
  const std::vector<ImuMeasurement> all = imu_test::read_euroc_imu(imu_file);
  std::vector<ImuMeasurement> imu;
  for (const ImuMeasurement& m : all) {
    if (m.t_ns >= kFirstImageNs && m.t_ns <= kLastImageNs) imu.push_back(m);
  }
  ASSERT_GT(imu.size(), 900U);
  const std::vector<GroundTruthState> gt = imu_test::read_euroc_ground_truth(gt_file);

  StaticInitializer init(StaticInitializerConfig{}, test::euroc_imu_noise());
  std::size_t k = 0;
  for (; k < imu.size() && !init.initialized(); ++k) init.add(imu[k]);
  ASSERT_TRUE(init.initialized()) << "last window: accel-norm std " << init.last_window().accel_norm_std_mps2
                                  << " m/s^2, gyro std " << init.last_window().gyro_std_rps << " rad/s";
  const StaticInitialization& r = init.result();

  // Ground truth nearest the initialisation time (20 Hz, the MAV is parked).
  const auto g = std::min_element(gt.begin(), gt.end(), [&](const GroundTruthState& a, const GroundTruthState& b) {
    return std::abs(a.state.t_ns - r.state.t_ns) < std::abs(b.state.t_ns - r.state.t_ns);
  });
  ASSERT_LT(std::abs(g->state.t_ns - r.state.t_ns), 50'000'000);
  const RollPitch est = roll_pitch_of(r.state.R_w_i);
  const RollPitch ref = roll_pitch_of(g->state.R_w_i);
  // Roll is near 180 deg here (the VI-sensor hangs upside down): wrap the differences.
  const double droll_deg = std::remainder(est.roll_rad - ref.roll_rad, 2.0 * M_PI) * kRadToDeg;
  const double dpitch_deg = std::remainder(est.pitch_rad - ref.pitch_rad, 2.0 * M_PI) * kRadToDeg;
  const double tilt_deg = tilt_angle_between(r.state.R_w_i, g->state.R_w_i) * kRadToDeg;
  const double bg_err = (r.bias.gyro_rps - g->bias.gyro_rps).norm();
  std::printf("static init: after %.3f s (window %zu samples, %.3f s; accel-norm std %.3f m/s^2, "
              "gyro std %.4f rad/s)\n",
              static_cast<double>(r.time_to_initialize_ns) * 1e-9, r.window.samples, r.window.span_s,
              r.window.accel_norm_std_mps2, r.window.gyro_std_rps);
  std::printf("  roll %.3f deg (gt %.3f), pitch %.3f deg (gt %.3f): errors %.3f / %.3f deg, tilt %.3f deg\n",
              est.roll_rad * kRadToDeg, ref.roll_rad * kRadToDeg, est.pitch_rad * kRadToDeg,
              ref.pitch_rad * kRadToDeg, droll_deg, dpitch_deg, tilt_deg);
  std::printf("  gyro bias (%.5f %.5f %.5f) rad/s, gt (%.5f %.5f %.5f), error %.5f rad/s\n",
              r.bias.gyro_rps.x(), r.bias.gyro_rps.y(), r.bias.gyro_rps.z(), g->bias.gyro_rps.x(),
              g->bias.gyro_rps.y(), g->bias.gyro_rps.z(), bg_err);
  EXPECT_LT(std::abs(droll_deg), 1.0);
  EXPECT_LT(std::abs(dpitch_deg), 1.0);
  EXPECT_LT(bg_err, 0.005);
  EXPECT_LE(r.time_to_initialize_ns, kLastImageNs - kFirstImageNs);
  EXPECT_GE(r.time_to_initialize_ns, 1'000'000'000 - 5'000'000);  // window_s = 1 s

  // Dead reckoning from the initial state over the rest of the parked excerpt.
  ImuPropagator prop(test::euroc_imu_noise());
  prop.reset(r.state, r.bias, r.covariance);
  prop.add(imu[k - 1]);  // the sample at the state time
  for (; k < imu.size(); ++k) {
    ASSERT_EQ(prop.add(imu[k]), ImuPropagationStatus::kPropagated);
  }
  const double span_s = static_cast<double>(prop.propagated_ns()) * 1e-9;
  const double drift_m = prop.state().p_w.norm();
  const double sigma_p = std::sqrt(prop.covariance().block<3, 3>(kPos, kPos).trace());
  const auto g_end = std::min_element(gt.begin(), gt.end(), [&](const GroundTruthState& a, const GroundTruthState& b) {
    return std::abs(a.state.t_ns - prop.t_ns()) < std::abs(b.state.t_ns - prop.t_ns());
  });
  const double gt_motion_m = (g_end->state.p_w - g->state.p_w).norm();
  std::printf("  IMU-only drift over %.3f s parked: %.3f m (horizontal %.3f, vertical %.3f; |v| %.3f m/s), "
              "1-sigma from covariance %.3f m; ground truth moved %.4f m\n",
              span_s, drift_m, prop.state().p_w.head<2>().norm(), prop.state().p_w.z(),
              prop.state().v_w.norm(), sigma_p, gt_motion_m);
  EXPECT_GT(span_s, 3.0);
  EXPECT_LT(drift_m, 0.5);
  // The covariance must not be over-confident about the drift it allows.
  EXPECT_LT(drift_m, 3.0 * sigma_p);
}

}  // namespace
}  // namespace vio::core
