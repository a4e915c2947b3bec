// ATE / RPE / statistics on cases small enough to work out by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

#include "vio/core/trajectory/trajectory_metrics.hpp"

namespace vio::core {
namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

TEST(ErrorStatistics, MatchesHandComputedValues) {
  const ErrorStatistics s = compute_statistics({3.0, 1.0, 4.0, 2.0});
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.median, 2.5);  // mean of the two middles
  EXPECT_DOUBLE_EQ(s.rmse, std::sqrt(30.0 / 4.0));
  EXPECT_DOUBLE_EQ(s.std, std::sqrt(1.25));  // population std, as numpy
  EXPECT_DOUBLE_EQ(s.min, 1.0);
  EXPECT_DOUBLE_EQ(s.max, 4.0);
  EXPECT_EQ(s.count, 4U);
  EXPECT_DOUBLE_EQ(compute_statistics({5.0, 1.0, 3.0}).median, 3.0);
  EXPECT_EQ(compute_statistics({}).count, 0U);
}

TEST(TrajectoryLength, SumsSegments) {
  Trajectory t;
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(3, 4, 0), Eigen::Vector3d(3, 4, 2)}) {
    StampedPose s;
    s.position_m = p;
    t.poses.push_back(s);
  }
  EXPECT_DOUBLE_EQ(trajectory_length_m(t), 7.0);
  const std::vector<double> d = distances_from_start_m(t);
  ASSERT_EQ(d.size(), 3U);
  EXPECT_DOUBLE_EQ(d[1], 5.0);
}

MatchedTrajectories random_matched(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  MatchedTrajectories m;
  for (std::size_t k = 0; k < n; ++k) {
    StampedPose p;
    p.t_ns = static_cast<int64_t>(k);
    p.position_m = Eigen::Vector3d(g(rng), g(rng), g(rng)) * 3.0;
    p.orientation = Eigen::Quaterniond(Eigen::Vector4d(g(rng), g(rng), g(rng), g(rng)).normalized());
    m.gt.poses.push_back(p);
  }
  m.est = m.gt;
  return m;
}

TEST(AbsoluteErrors, PerfectTrajectoryIsZero) {
  const MatchedTrajectories m = random_matched(100, 1);
  const AbsoluteErrors e = compute_absolute_errors(m, Similarity3{});
  EXPECT_EQ(e.translation.rmse, 0.0);
  EXPECT_EQ(e.translation.max, 0.0);
  EXPECT_LT(e.rotation.max, 1e-6);  // acos-free angle: ~1e-14 rad
}

TEST(AbsoluteErrors, PerfectButRigidlyMovedTrajectoryIsZeroAfterSe3Alignment) {
  MatchedTrajectories m = random_matched(100, 2);
  const Eigen::Quaterniond q(Eigen::AngleAxisd(2.0, Eigen::Vector3d(1, -1, 0.3).normalized()));
  for (StampedPose& p : m.est.poses) {
    p.position_m = q * p.position_m + Eigen::Vector3d(10, -5, 2);
    p.orientation = q * p.orientation;
  }
  const Similarity3 T = align_trajectories(m, {AlignmentType::kSe3, 0});
  const AbsoluteErrors e = compute_absolute_errors(m, T);
  EXPECT_LT(e.translation.max, 1e-9);
  EXPECT_LT(e.rotation.max, 1e-7);
  // Unaligned, the same estimate is far off: the metric does respond.
  EXPECT_GT(compute_absolute_errors(m, Similarity3{}).translation.rmse, 1.0);
}

TEST(AbsoluteErrors, HandComputedOffsets) {
  // Two poses; the estimate is 0.3 m off in x at pose 0 and rotated 10° about z at pose 1.
  MatchedTrajectories m;
  StampedPose a;
  StampedPose b;
  b.position_m = Eigen::Vector3d(1, 0, 0);
  m.gt.poses = {a, b};
  m.est.poses = {a, b};
  m.est.poses[0].position_m.x() += 0.3;
  m.est.poses[1].orientation = Eigen::Quaterniond(Eigen::AngleAxisd(10.0 / kDeg, Eigen::Vector3d::UnitZ()));
  const AbsoluteErrors e = compute_absolute_errors(m, Similarity3{});
  EXPECT_NEAR(e.translation_m[0], 0.3, 1e-15);
  EXPECT_NEAR(e.translation_m[1], 0.0, 1e-15);
  EXPECT_NEAR(e.rotation_deg[1], 10.0, 1e-12);
  EXPECT_NEAR(e.translation.rmse, std::sqrt(0.09 / 2.0), 1e-15);
}

// gt: x = 0, 1, 2, 3, 4 m with identity orientation. est: 10 % too long steps and yaw 0.01 rad * k.
MatchedTrajectories straight_line() {
  MatchedTrajectories m;
  for (int k = 0; k < 5; ++k) {
    StampedPose g;
    g.t_ns = k;
    g.position_m = Eigen::Vector3d(k, 0, 0);
    StampedPose e = g;
    e.position_m = Eigen::Vector3d(1.1 * k, 0, 0);
    e.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.01 * k, Eigen::Vector3d::UnitZ()));
    m.gt.poses.push_back(g);
    m.est.poses.push_back(e);
  }
  return m;
}

TEST(RelativeErrors, HandComputedStraightLine) {
  // distance 2 m, max_dist_diff 0.4 m: pairs (0,2), (1,3), (2,4); start 3 would need D = 5 (> 4.4).
  const RelativeErrors r = compute_relative_errors(straight_line(), 2.0);
  ASSERT_EQ(r.pairs, 3U);
  for (std::size_t i = 0; i < 3; ++i) {
    // ΔT_est = T_i⁻¹ T_{i+2}: translation R_z(-0.01 i) (2.2, 0, 0), rotation R_z(0.02).
    // ΔT_gt = (2, 0, 0), identity. Error translation = R_z(-0.01 i)(2.2,0,0) - (2,0,0).
    const double a = 0.01 * static_cast<double>(i);
    const double t_err = std::hypot(2.2 * std::cos(a) - 2.0, 2.2 * std::sin(a));
    EXPECT_NEAR(r.translation_pct[i], t_err / 2.0 * 100.0, 1e-12) << i;
    EXPECT_NEAR(r.rotation_deg_per_m[i], 0.02 * kDeg / 2.0, 1e-12) << i;
  }
  EXPECT_NEAR(r.translation_pct[0], 10.0, 1e-12);  // i = 0: 0.2 m over 2 m
}

TEST(RelativeErrors, ScaleCorrectionRemovesScaleDrift) {
  MatchedTrajectories m = straight_line();
  for (StampedPose& p : m.est.poses) {
    p.orientation = Eigen::Quaterniond::Identity();
  }
  const RelativeErrors r = compute_relative_errors(m, 2.0, 1.0 / 1.1);
  ASSERT_EQ(r.pairs, 3U);
  EXPECT_LT(r.translation_pct_stats.max, 1e-12);
  EXPECT_NEAR(compute_relative_errors(m, 2.0).translation_pct_stats.mean, 10.0, 1e-12);
}

TEST(RelativeErrors, ClosestEndPoseWithinTwentyPercent) {
  // D = 0, 1, 2, 3, 4. distance 1.3 m allows 0.26 m: the nearest end (1 m on) is 0.3 m off, so no pairs.
  EXPECT_EQ(compute_relative_errors(straight_line(), 1.3).pairs, 0U);
  // distance 1.2 m allows 0.24 m: the end 1 m on (0.2 m off) is taken, for starts 0..3.
  EXPECT_EQ(compute_relative_errors(straight_line(), 1.2).pairs, 4U);
  EXPECT_THROW((void)compute_relative_errors(straight_line(), 0.0), std::invalid_argument);
}

TEST(RelativeErrors, DefaultDistancesTruncateToCentimetres) {
  const std::vector<double> d = default_rpe_distances_m(75.648904572);
  ASSERT_EQ(d.size(), 5U);
  EXPECT_DOUBLE_EQ(d[0], 7.56);
  EXPECT_DOUBLE_EQ(d[1], 15.12);
  EXPECT_DOUBLE_EQ(d[2], 22.69);
  EXPECT_DOUBLE_EQ(d[4], 37.82);
  EXPECT_TRUE(default_rpe_distances_m(0.01).empty());
}

}  // namespace
}  // namespace vio::core
