// SO(3) maps against independent references: Eigen's AngleAxis, central finite differences of the
// defining relations (Forster 2017 eqs. 7 and 9) and continuity across the small-angle switch.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include <Eigen/Geometry>

#include "vio/core/imu/so3.hpp"

namespace vio::core {
namespace {

std::vector<Eigen::Vector3d> test_vectors() {
  std::vector<Eigen::Vector3d> out;
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  const double norms[] = {0.0, 1e-12, 1e-8, 1e-5, 1e-3, 0.999e-2, 1.001e-2, 0.1, 1.0, 2.5, 3.1};
  for (double r : norms) {
    for (int k = 0; k < 4; ++k) {
      Eigen::Vector3d d(n(rng), n(rng), n(rng));
      out.push_back(r * d.normalized());
    }
  }
  return out;
}

TEST(So3, HatVeeAndCrossProduct) {
  const Eigen::Vector3d w(0.3, -1.2, 2.0);
  const Eigen::Vector3d v(-0.7, 0.1, 0.4);
  EXPECT_LT((hat(w) * v - w.cross(v)).norm(), 1e-15);
  EXPECT_LT((vee(hat(w)) - w).norm(), 1e-15);
  EXPECT_LT((hat(w) + hat(w).transpose()).norm(), 1e-15);
}

TEST(So3, ExpMatchesAngleAxis) {
  for (const Eigen::Vector3d& phi : test_vectors()) {
    const double t = phi.norm();
    const Eigen::Matrix3d ref =
        t > 0.0 ? Eigen::AngleAxisd(t, phi / t).toRotationMatrix() : Eigen::Matrix3d::Identity();
    EXPECT_LT((so3_exp(phi) - ref).norm(), 1e-14) << phi.transpose();
    EXPECT_LT((so3_exp(phi).transpose() * so3_exp(phi) - Eigen::Matrix3d::Identity()).norm(), 1e-14);
  }
}

TEST(So3, LogInvertsExpIncludingNearPi) {
  for (const Eigen::Vector3d& phi : test_vectors()) {
    EXPECT_LT((so3_log(so3_exp(phi)) - phi).norm(), 1e-13 * std::max(1.0, phi.norm()))
        << phi.transpose();
  }
  // Close to pi: log must return the angle, with either sign of the axis.
  const Eigen::Vector3d axis = Eigen::Vector3d(1.0, 2.0, -0.5).normalized();
  for (double t : {M_PI - 1e-3, M_PI - 1e-7, M_PI}) {
    const Eigen::Vector3d phi = so3_log(so3_exp(t * axis));
    EXPECT_NEAR(phi.norm(), t, 1e-9);
    EXPECT_NEAR(std::abs(phi.normalized().dot(axis)), 1.0, 1e-9);
  }
}

// Jr: Exp(phi + d) = Exp(phi) Exp(Jr(phi) d) to first order, so column k of Jr is
// Log(Exp(phi)^T Exp(phi + h e_k)) / h, evaluated with a central difference.
TEST(So3, RightJacobianMatchesNumerical) {
  const double h = 1e-6;
  for (const Eigen::Vector3d& phi : test_vectors()) {
    Eigen::Matrix3d num;
    const Eigen::Matrix3d R_T = so3_exp(phi).transpose();
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d e = Eigen::Vector3d::Unit(k) * h;
      num.col(k) = (so3_log(R_T * so3_exp(phi + e)) - so3_log(R_T * so3_exp(phi - e))) / (2.0 * h);
    }
    EXPECT_LT((num - so3_right_jacobian(phi)).norm(), 1e-8) << phi.transpose();
  }
}

// Jr^-1: Log(Exp(phi) Exp(d)) = phi + Jr^-1(phi) d to first order.
TEST(So3, RightJacobianInverseMatchesNumericalAndInvertsJr) {
  const double h = 1e-6;
  for (const Eigen::Vector3d& phi : test_vectors()) {
    if (phi.norm() > 3.0) continue;  // near pi, Log's branch cut is within reach of h
    Eigen::Matrix3d num;
    const Eigen::Matrix3d R = so3_exp(phi);
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d e = Eigen::Vector3d::Unit(k) * h;
      num.col(k) = (so3_log(R * so3_exp(e)) - so3_log(R * so3_exp(-e))) / (2.0 * h);
    }
    EXPECT_LT((num - so3_right_jacobian_inverse(phi)).norm(), 1e-8) << phi.transpose();
    EXPECT_LT((so3_right_jacobian(phi) * so3_right_jacobian_inverse(phi) -
               Eigen::Matrix3d::Identity()).norm(), 1e-13)
        << phi.transpose();
  }
}

// The Taylor branch and the closed form agree across the switch at kSo3SmallAngleRad.
TEST(So3, SmallAngleSeriesContinuousAtSwitch) {
  const Eigen::Vector3d axis = Eigen::Vector3d(0.2, -0.9, 0.4).normalized();
  // The inputs differ by ~1e-17 rad; a dropped series term would show as >1e-11.
  const Eigen::Vector3d below = axis * (kSo3SmallAngleRad * (1.0 - 1e-15));
  const Eigen::Vector3d above = axis * (kSo3SmallAngleRad * (1.0 + 1e-15));
  ASSERT_LT(below.norm(), kSo3SmallAngleRad);
  ASSERT_GE(above.norm(), kSo3SmallAngleRad);
  EXPECT_LT((so3_exp(below) - so3_exp(above)).norm(), 1e-15);
  EXPECT_LT((so3_right_jacobian(below) - so3_right_jacobian(above)).norm(), 1e-14);
  EXPECT_LT((so3_right_jacobian_inverse(below) - so3_right_jacobian_inverse(above)).norm(), 1e-14);
  // First-order behaviour at tiny angles.
  const Eigen::Vector3d tiny = axis * 1e-9;
  EXPECT_LT((so3_right_jacobian(tiny) - (Eigen::Matrix3d::Identity() - 0.5 * hat(tiny))).norm(),
            1e-18);
}

}  // namespace
}  // namespace vio::core
