// Association and Umeyama / 4-DoF alignment: known transforms must be recovered exactly.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

#include "vio/core/trajectory/alignment.hpp"
#include "vio/core/trajectory/association.hpp"

namespace vio::core {
namespace {

Trajectory stamped(const std::vector<double>& t_s) {
  Trajectory t;
  for (double s : t_s) {
    StampedPose p;
    p.t_ns = static_cast<int64_t>(std::llround(s * 1e9));
    t.poses.push_back(p);
  }
  return t;
}

TEST(Association, ClosestUniqueWithinTolerance) {
  // gt at 0, 0.1, 0.2, 0.3; est at 0.005, 0.009 (both nearest to gt 0), 0.19, 0.5 (no partner).
  const Trajectory gt = stamped({0.0, 0.1, 0.2, 0.3});
  const Trajectory est = stamped({0.005, 0.009, 0.19, 0.5});
  const std::vector<PoseMatch> m = associate(gt, est, {0.02, 0.0});
  ASSERT_EQ(m.size(), 2U);
  EXPECT_EQ(m[0].gt_index, 0U);  // 0.005 is closer to 0 than 0.009: it wins, 0.009 stays unmatched
  EXPECT_EQ(m[0].est_index, 0U);
  EXPECT_EQ(m[1].gt_index, 2U);
  EXPECT_EQ(m[1].est_index, 2U);
}

TEST(Association, ToleranceIsStrictAndOffsetShiftsEstimate) {
  const Trajectory gt = stamped({1.0, 2.0, 3.0});
  const Trajectory est = stamped({0.5, 1.5, 2.5});
  EXPECT_TRUE(associate(gt, est, {0.02, 0.0}).empty());
  const std::vector<PoseMatch> m = associate(gt, est, {0.02, 0.5});
  ASSERT_EQ(m.size(), 3U);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(m[k].gt_index, k);
    EXPECT_EQ(m[k].est_index, k);
  }
  // |diff| == tolerance is not a match (associate.py uses '<').
  EXPECT_TRUE(associate(stamped({1.0}), stamped({1.02}), {0.02, 0.0}).empty());
  EXPECT_EQ(associate(stamped({1.0}), stamped({1.0199}), {0.02, 0.0}).size(), 1U);
}

TEST(Association, KittiByIndexAndMixingIsAnError) {
  Trajectory a = stamped({0, 0, 0});
  a.has_timestamps = false;
  Trajectory b = stamped({0, 0});
  b.has_timestamps = false;
  EXPECT_EQ(associate(a, b).size(), 2U);
  EXPECT_THROW((void)associate(a, stamped({0.0, 1.0})), std::invalid_argument);
  EXPECT_THROW((void)associate(stamped({0.0}), stamped({0.0}), {0.0, 0.0}), std::invalid_argument);
  EXPECT_THROW((void)associate(stamped({0.0}), stamped({0.0}), {0.02, 1e300}), std::invalid_argument);
}

// Random 3-D trajectory (est frame) and gt = T applied to it.
struct Pair {
  MatchedTrajectories m;
};

Eigen::Quaterniond random_rotation(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Eigen::Quaterniond(Eigen::Vector4d(n(rng), n(rng), n(rng), n(rng)).normalized());
}

MatchedTrajectories make_pair(const Similarity3& T, std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-5.0, 5.0);
  MatchedTrajectories m;
  const Eigen::Quaterniond q(T.R);
  for (std::size_t k = 0; k < n; ++k) {
    StampedPose e;
    e.t_ns = static_cast<int64_t>(k) * 50000000;
    e.position_m = Eigen::Vector3d(u(rng), u(rng), u(rng));
    e.orientation = random_rotation(rng);
    StampedPose g = e;
    g.position_m = T.apply(e.position_m);
    g.orientation = q * e.orientation;
    m.est.poses.push_back(e);
    m.gt.poses.push_back(g);
  }
  return m;
}

void expect_recovered(const Similarity3& truth, const Similarity3& got, double tol) {
  EXPECT_LT((truth.R - got.R).cwiseAbs().maxCoeff(), tol) << "R\n" << got.R << "\nexpected\n" << truth.R;
  EXPECT_LT((truth.t - got.t).cwiseAbs().maxCoeff(), tol) << "t " << got.t.transpose();
  EXPECT_NEAR(truth.scale, got.scale, tol);
}

TEST(Alignment, Sim3RecoversRandomSimilarity) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> s(0.2, 5.0);
  std::uniform_real_distribution<double> u(-20.0, 20.0);
  for (int trial = 0; trial < 20; ++trial) {
    Similarity3 T;
    T.R = random_rotation(rng).toRotationMatrix();
    T.t = Eigen::Vector3d(u(rng), u(rng), u(rng));
    T.scale = s(rng);
    const MatchedTrajectories m = make_pair(T, 100, 100 + static_cast<unsigned>(trial));
    expect_recovered(T, align_trajectories(m, {AlignmentType::kSim3, 0}), 1e-9);
  }
}

TEST(Alignment, Se3RecoversRandomRigidTransform) {
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> u(-20.0, 20.0);
  for (int trial = 0; trial < 20; ++trial) {
    Similarity3 T;
    T.R = random_rotation(rng).toRotationMatrix();
    T.t = Eigen::Vector3d(u(rng), u(rng), u(rng));
    const MatchedTrajectories m = make_pair(T, 50, 200 + static_cast<unsigned>(trial));
    const Similarity3 got = align_trajectories(m, {AlignmentType::kSe3, 0});
    expect_recovered(T, got, 1e-9);
    EXPECT_EQ(got.scale, 1.0);
  }
}

TEST(Alignment, PosYawRecoversTranslationAndYaw) {
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> yaw(-std::numbers::pi, std::numbers::pi);
  std::uniform_real_distribution<double> u(-20.0, 20.0);
  for (int trial = 0; trial < 20; ++trial) {
    Similarity3 T;
    T.R = Eigen::AngleAxisd(yaw(rng), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T.t = Eigen::Vector3d(u(rng), u(rng), u(rng));
    const MatchedTrajectories m = make_pair(T, 30, 300 + static_cast<unsigned>(trial));
    expect_recovered(T, align_trajectories(m, {AlignmentType::kPosYaw, 0}), 1e-9);
  }
}

TEST(Alignment, PosYawNeverTiltsGravity) {
  // The true transform has roll: posyaw must still return a rotation about z only (and se3 the roll).
  Similarity3 T;
  T.R = (Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX())).toRotationMatrix();
  T.t = Eigen::Vector3d(1, 2, 3);
  const MatchedTrajectories m = make_pair(T, 40, 5);
  const Similarity3 got = align_trajectories(m, {AlignmentType::kPosYaw, 0});
  EXPECT_NEAR((got.R * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-12);
  expect_recovered(T, align_trajectories(m, {AlignmentType::kSe3, 0}), 1e-9);
}

TEST(Alignment, FirstNUsesOnlyThosePoses) {
  Similarity3 T;
  T.R = Eigen::AngleAxisd(1.1, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  T.t = Eigen::Vector3d(-4, 0.5, 2);
  T.scale = 1.7;
  MatchedTrajectories m = make_pair(T, 60, 6);
  for (std::size_t k = 20; k < 60; ++k) {
    m.gt.poses[k].position_m += Eigen::Vector3d(3.0, -2.0, 1.0);  // later poses disagree
  }
  expect_recovered(T, align_trajectories(m, {AlignmentType::kSim3, 20}), 1e-9);
  const Similarity3 all = align_trajectories(m, {AlignmentType::kSim3, 0});
  EXPECT_GT((all.t - T.t).norm(), 0.1);
}

TEST(Alignment, SinglePoseAlignsFirstPose) {
  Similarity3 T;
  T.R = Eigen::AngleAxisd(-0.4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.t = Eigen::Vector3d(1, -1, 0.5);
  const MatchedTrajectories m = make_pair(T, 10, 7);
  expect_recovered(T, align_trajectories(m, {AlignmentType::kPosYaw, 1}), 1e-12);
  expect_recovered(T, align_trajectories(m, {AlignmentType::kSe3, 1}), 1e-12);
  EXPECT_THROW((void)align_trajectories(m, {AlignmentType::kSim3, 1}), std::invalid_argument);
}

TEST(Alignment, NoneIsIdentityAndDegenerateInputIsRejected) {
  const MatchedTrajectories m = make_pair(Similarity3{}, 5, 8);
  const Similarity3 none = align_trajectories(m, {AlignmentType::kNone, 0});
  EXPECT_EQ(none.R, Eigen::Matrix3d::Identity());
  EXPECT_EQ(none.t, Eigen::Vector3d::Zero());

  MatchedTrajectories line;  // collinear points: rotation about the line is unobservable
  for (int k = 0; k < 10; ++k) {
    StampedPose p;
    p.position_m = Eigen::Vector3d(k, 2.0 * k, 0.0);
    line.gt.poses.push_back(p);
    line.est.poses.push_back(p);
  }
  EXPECT_THROW((void)align_trajectories(line, {AlignmentType::kSe3, 0}), std::invalid_argument);
  EXPECT_NO_THROW((void)align_trajectories(line, {AlignmentType::kPosYaw, 0}));  // yaw is observable here

  MatchedTrajectories vertical;  // all on one vertical line: yaw unobservable
  for (int k = 0; k < 10; ++k) {
    StampedPose p;
    p.position_m = Eigen::Vector3d(1.0, 1.0, k);
    vertical.gt.poses.push_back(p);
    vertical.est.poses.push_back(p);
  }
  EXPECT_THROW((void)align_trajectories(vertical, {AlignmentType::kPosYaw, 0}), std::invalid_argument);
  EXPECT_THROW((void)align_trajectories(MatchedTrajectories{}, {AlignmentType::kSe3, 0}), std::invalid_argument);
}

TEST(Alignment, ApplyAlignmentMapsPosesOntoGroundTruth) {
  Similarity3 T;
  T.R = Eigen::AngleAxisd(0.3, Eigen::Vector3d(0, 1, 1).normalized()).toRotationMatrix();
  T.t = Eigen::Vector3d(2, 3, 4);
  T.scale = 0.5;
  const MatchedTrajectories m = make_pair(T, 10, 9);
  const Trajectory a = apply_alignment(m.est, T);
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_LT((a.poses[k].position_m - m.gt.poses[k].position_m).norm(), 1e-12);
    EXPECT_LT(a.poses[k].orientation.angularDistance(m.gt.poses[k].orientation), 1e-12);
  }
}

TEST(AlignmentNames, ParseAndPrint) {
  for (AlignmentType t : {AlignmentType::kNone, AlignmentType::kSe3, AlignmentType::kSim3, AlignmentType::kPosYaw}) {
    EXPECT_EQ(alignment_type_from_string(to_string(t)), t);
  }
  EXPECT_FALSE(alignment_type_from_string("SE3").has_value());
}

}  // namespace
}  // namespace vio::core
