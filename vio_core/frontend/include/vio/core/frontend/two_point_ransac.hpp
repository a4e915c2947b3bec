#pragma once
// Outlier rejection for frame-to-frame tracks when the relative rotation is known from the gyro
// (Kneip, Chli, Siegwart, "Robust Real-Time Visual Odometry with a Single Camera and an IMU",
// BMVC 2011; Troiani et al., "2-Point-based Outlier Rejection for Camera-Imu Systems", ICRA 2014).
//
// With R = R_c1_c0 given, the epipolar constraint x1^T [t]x R x0 = 0 is linear in the unknown
// translation direction t:  a^T t = 0 with a = (R x0) x x1. Two correspondences fix t = a_1 x a_2.
// Why this and not the 5-point essential matrix: 2-point samples need ~10x fewer RANSAC iterations
// at the same confidence (log(1-p)/log(1-w^2) vs /log(1-w^5)), there is one model per sample instead
// of up to ten, and a rotation-only frame (t ~ 0, a parked MAV) is no degeneracy: every inlier has
// x1 ~ R x0 and so a tiny epipolar distance whatever t is chosen, while the 5-point solver's E is
// then undetermined.
//
// A rotation-only hypothesis (t = 0, residual |x1 - pi(R x0)|) competes with the sampled models, so
// that without parallax mistracks along a spurious epipolar line are still rejected.
// Residual: distance of x1 to the epipolar line l = t x (R x0) in the normalised plane,
//   d = |x1^T l| / sqrt(l_x^2 + l_y^2), reported in pixels as d * focal_px.
#include <cstddef>
#include <cstdint>
#include <random>
#include <vector>

#include <Eigen/Core>

#include "vio/core/frontend/front_end_config.hpp"

namespace vio::core {

// Epipolar distance (normalised units) of x1 to the line of x0 under x1^T [t]x R x0 = 0. 0 when the
// line is undefined (t parallel to R x0).
double epipolar_distance(const Eigen::Matrix3d& R_c1_c0, const Eigen::Vector3d& t_c1_c0, const Eigen::Vector2d& x0,
                         const Eigen::Vector2d& x1);

class TwoPointRansac {
 public:
  // focal_px converts threshold_px into the normalised plane. Throws std::invalid_argument on bad
  // config (threshold <= 0, confidence outside (0, 1), max_iterations < 1, focal <= 0).
  TwoPointRansac(const RansacConfig& config, double focal_px, std::size_t capacity);

  // inlier[k] = 1 for correspondences consistent with the best model. Returns the inlier count.
  // With fewer than 3 correspondences everything is accepted (nothing to vote with).
  std::size_t run(const Eigen::Matrix3d& R_c1_c0, const std::vector<Eigen::Vector2d>& x0,
                  const std::vector<Eigen::Vector2d>& x1, std::vector<uint8_t>& inlier);

  // Unit translation direction of the last refined model (sign arbitrary); zero if none or rotation-only.
  const Eigen::Vector3d& translation_direction() const { return t_best_; }
  int last_iterations() const { return iterations_; }

 private:
  std::size_t count_inliers(const Eigen::Vector3d& t, std::vector<uint8_t>* mark) const;

  RansacConfig config_;
  double threshold_;  // normalised units
  std::mt19937 rng_;
  std::vector<Eigen::Vector3d> a_;   // (R x0) x x1
  std::vector<Eigen::Vector3d> rx0_; // R x0
  std::vector<Eigen::Vector3d> x1h_; // x1 homogeneous
  Eigen::Vector3d t_best_ = Eigen::Vector3d::Zero();
  int iterations_ = 0;
};

}  // namespace vio::core
