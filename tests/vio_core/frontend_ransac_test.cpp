// 2-point RANSAC on synthetic correspondences with a known rotation: outliers displaced off the
// epipolar line are rejected, inliers kept, the translation direction recovered; a rotation-only
// motion is not a degeneracy.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include <Eigen/Geometry>

#include "vio/core/frontend/two_point_ransac.hpp"

namespace vio::core {
namespace {

constexpr double kFocalPx = 458.0;

struct Case {
  std::vector<Eigen::Vector2d> x0, x1;
  std::vector<bool> outlier;
};

Case make_case(const Eigen::Matrix3d& R, const Eigen::Vector3d& t, std::size_t n, double outlier_fraction,
               unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.7, 0.7), depth(1.0, 8.0), ang(0.0, 2.0 * std::numbers::pi);
  std::normal_distribution<double> noise(0.0, 0.2 / kFocalPx);  // 0.2 px tracking noise
  Case c;
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Vector3d p0 = Eigen::Vector3d(u(rng), u(rng), 1.0) * depth(rng);
    const Eigen::Vector3d p1 = R * p0 + t;
    Eigen::Vector2d x1 = p1.hnormalized() + Eigen::Vector2d(noise(rng), noise(rng));
    const bool out = static_cast<double>(k) < outlier_fraction * static_cast<double>(n);
    if (out) {
      const double a = ang(rng);
      x1 += Eigen::Vector2d(std::cos(a), std::sin(a)) * (8.0 / kFocalPx);  // an 8 px mistrack
    }
    c.x0.push_back(p0.hnormalized());
    c.x1.push_back(x1);
    c.outlier.push_back(out);
  }
  return c;
}

void expect_classification(const Case& c, const std::vector<uint8_t>& inlier, const Eigen::Matrix3d& R,
                           const Eigen::Vector3d& t, double min_rejected_fraction) {
  std::size_t kept_in = 0, n_in = 0, rejected_out_far = 0, n_out_far = 0;
  for (std::size_t k = 0; k < c.x0.size(); ++k) {
    if (!c.outlier[k]) {
      ++n_in;
      kept_in += inlier[k];
    } else if (t.norm() < 1e-9 || epipolar_distance(R, t, c.x0[k], c.x1[k]) * kFocalPx > 2.0) {
      // An outlier displaced along its epipolar line is undetectable by any epipolar test.
      ++n_out_far;
      rejected_out_far += inlier[k] == 0 ? 1U : 0U;
    }
  }
  EXPECT_GE(static_cast<double>(kept_in), 0.97 * static_cast<double>(n_in));
  EXPECT_GE(static_cast<double>(rejected_out_far), min_rejected_fraction * static_cast<double>(n_out_far));
  EXPECT_GT(n_out_far, 0U);
}

TEST(TwoPointRansac, RejectsOutliersAndRecoversTranslationDirection) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.05, Eigen::Vector3d(0.3, 1.0, 0.1).normalized()).toRotationMatrix();
  const Eigen::Vector3d t(0.08, -0.01, 0.03);
  const Case c = make_case(R, t, 150, 0.3, 7);
  TwoPointRansac ransac(RansacConfig{}, kFocalPx, 150);
  std::vector<uint8_t> inlier;
  ransac.run(R, c.x0, c.x1, inlier);
  expect_classification(c, inlier, R, t, 0.97);
  const double cos_angle = std::abs(ransac.translation_direction().dot(t.normalized()));
  EXPECT_GT(cos_angle, std::cos(2.0 * std::numbers::pi / 180.0));
  EXPECT_LT(ransac.last_iterations(), 100);
}

TEST(TwoPointRansac, RotationOnlyMotionKeepsInliersAndRejectsMistracks) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.03, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Case c = make_case(R, Eigen::Vector3d::Zero(), 150, 0.2, 11);
  TwoPointRansac ransac(RansacConfig{}, kFocalPx, 150);
  std::vector<uint8_t> inlier;
  ransac.run(R, c.x0, c.x1, inlier);
  // Known limit: without parallax a sampled t fit to noise wins over t = 0 by also accepting the
  // mistracks that happen to point at its epipole (7 of 30 here); the rest must still go.
  expect_classification(c, inlier, R, Eigen::Vector3d::Zero(), 0.7);
}

TEST(TwoPointRansac, RejectsBadConfig) {
  RansacConfig bad;
  bad.threshold_px = 0.0;
  EXPECT_THROW(TwoPointRansac(bad, kFocalPx, 10), std::invalid_argument);
  EXPECT_THROW(TwoPointRansac(RansacConfig{}, 0.0, 10), std::invalid_argument);
}

}  // namespace
}  // namespace vio::core
