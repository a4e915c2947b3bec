#pragma once
// Accuracy metrics of Zhang & Scaramuzza, "A Tutorial on Quantitative Trajectory Evaluation for
// Visual(-Inertial) Odometry", IROS 2018: absolute trajectory error (Sec. IV-A, after alignment) and
// relative error over sub-trajectories of given travelled length (Sec. IV-B, rpg_trajectory_evaluation).

#include <cstddef>
#include <vector>

#include "vio/core/trajectory/alignment.hpp"
#include "vio/core/trajectory/association.hpp"

namespace vio::core {

// Statistics as rpg's results_writer.compute_statistics: population std, median of the two middles.
struct ErrorStatistics {
  double rmse = 0.0;
  double mean = 0.0;
  double median = 0.0;
  double std = 0.0;
  double min = 0.0;
  double max = 0.0;
  std::size_t count = 0;
};

// All zero (count 0) for an empty input.
ErrorStatistics compute_statistics(const std::vector<double>& values);

// Sum of the distances between consecutive positions (metres).
double trajectory_length_m(const Trajectory& trajectory);
// Cumulative travelled distance at each pose, starting at 0.
std::vector<double> distances_from_start_m(const Trajectory& trajectory);

struct AbsoluteErrors {
  std::vector<double> translation_m;  // |p_gt - T_gt_est p_est| per matched pose
  std::vector<double> rotation_deg;   // angle of R_gt⁻¹ R R_est per matched pose
  ErrorStatistics translation;
  ErrorStatistics rotation;
};

AbsoluteErrors compute_absolute_errors(const MatchedTrajectories& matched, const Similarity3& T_gt_est);

struct RelativeErrors {
  double distance_m = 0.0;
  std::size_t pairs = 0;
  std::vector<double> translation_pct;     // |t(ΔT_gt⁻¹ ΔT_est)| / distance * 100 per pair
  std::vector<double> rotation_deg_per_m;  // angle(ΔT_gt⁻¹ ΔT_est) / distance per pair
  ErrorStatistics translation_pct_stats;
  ErrorStatistics rotation_deg_per_m_stats;
};

// rpg's relative error: for every start pose i, the end pose j >= i whose travelled ground-truth
// distance is closest to D_i + distance (accepted if off by less than max_dist_diff_m, rpg's
// default 20 % of distance); the relative motions ΔT = T_i⁻¹ T_j of gt and estimate are compared, the
// estimate's translation multiplied by `scale` (the sim3 scale, 1 otherwise). Invariant to the
// rigid part of the alignment, so it takes the unaligned estimate.
// Throws std::invalid_argument if distance_m is not positive.
RelativeErrors compute_relative_errors(const MatchedTrajectories& matched, double distance_m,
                                       double scale = 1.0, double max_dist_diff_m = -1.0);

// rpg's preset sub-trajectory lengths: each fraction of the length, truncated to centimetres
// (rpg Trajectory.compute_boxplot_distances); non-positive results are left out.
std::vector<double> default_rpe_distances_m(double length_m,
                                            const std::vector<double>& fractions = {0.1, 0.2, 0.3, 0.4, 0.5});

}  // namespace vio::core
