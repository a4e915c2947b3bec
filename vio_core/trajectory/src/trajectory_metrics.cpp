#include "vio/core/trajectory/trajectory_metrics.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace vio::core {

namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

// Rotation angle of a quaternion in [0, π], robust near 0 and π (atan2 of ‖v‖ and |w|).
double angle_rad(const Eigen::Quaterniond& q) {
  return 2.0 * std::atan2(q.vec().norm(), std::abs(q.w()));
}

}  // namespace

ErrorStatistics compute_statistics(const std::vector<double>& values) {
  ErrorStatistics s;
  s.count = values.size();
  if (values.empty()) {
    return s;
  }
  double sum = 0.0;
  double sum_sq = 0.0;
  s.min = values.front();
  s.max = values.front();
  for (double v : values) {
    sum += v;
    sum_sq += v * v;
    s.min = std::min(s.min, v);
    s.max = std::max(s.max, v);
  }
  const double n = static_cast<double>(values.size());
  s.mean = sum / n;
  s.rmse = std::sqrt(sum_sq / n);
  double var = 0.0;
  for (double v : values) {
    var += (v - s.mean) * (v - s.mean);
  }
  s.std = std::sqrt(var / n);
  std::vector<double> sorted = values;
  const std::size_t mid = sorted.size() / 2;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(mid), sorted.end());
  const double upper = sorted[mid];
  if (sorted.size() % 2 == 1) {
    s.median = upper;
  } else {
    const double lower = *std::max_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(mid));
    s.median = 0.5 * (lower + upper);
  }
  return s;
}

std::vector<double> distances_from_start_m(const Trajectory& trajectory) {
  std::vector<double> d;
  d.reserve(trajectory.size());
  double total = 0.0;
  for (std::size_t k = 0; k < trajectory.size(); ++k) {
    if (k > 0) {
      total += (trajectory.poses[k].position_m - trajectory.poses[k - 1].position_m).norm();
    }
    d.push_back(total);
  }
  return d;
}

double trajectory_length_m(const Trajectory& trajectory) {
  const std::vector<double> d = distances_from_start_m(trajectory);
  return d.empty() ? 0.0 : d.back();
}

AbsoluteErrors compute_absolute_errors(const MatchedTrajectories& matched, const Similarity3& T_gt_est) {
  AbsoluteErrors e;
  const std::size_t n = matched.size();
  e.translation_m.reserve(n);
  e.rotation_deg.reserve(n);
  const Eigen::Quaterniond q_align(T_gt_est.R);
  for (std::size_t k = 0; k < n; ++k) {
    const StampedPose& gt = matched.gt.poses[k];
    const StampedPose& est = matched.est.poses[k];
    e.translation_m.push_back((gt.position_m - T_gt_est.apply(est.position_m)).norm());
    // rpg compute_absolute_error: angle of R_w_est_aligned R_w_gtᵀ (the same angle as R_gtᵀ R_est_aligned).
    const Eigen::Quaterniond q_err = gt.orientation.conjugate() * (q_align * est.orientation);
    e.rotation_deg.push_back(angle_rad(q_err) * kRadToDeg);
  }
  e.translation = compute_statistics(e.translation_m);
  e.rotation = compute_statistics(e.rotation_deg);
  return e;
}

RelativeErrors compute_relative_errors(const MatchedTrajectories& matched, double distance_m, double scale,
                                       double max_dist_diff_m) {
  if (!(distance_m > 0.0) || !std::isfinite(distance_m)) {
    throw std::invalid_argument("relative error distance must be a positive number of metres");
  }
  if (max_dist_diff_m < 0.0) {
    max_dist_diff_m = 0.2 * distance_m;  // rpg compute_relative_error_at_subtraj_len default
  }
  RelativeErrors r;
  r.distance_m = distance_m;
  const std::vector<double> D = distances_from_start_m(matched.gt);
  const std::size_t n = D.size();
  for (std::size_t i = 0; i < n; ++i) {
    const double target = D[i] + distance_m;
    // D is non-decreasing: the closest j >= i is at the first D >= target or just before it. Ties go
    // to the earliest index, as rpg's linear scan with a strict '<' does.
    const auto first = D.begin() + static_cast<std::ptrdiff_t>(i);
    auto hi = std::lower_bound(first, D.end(), target);
    std::size_t best = n;
    double best_err = max_dist_diff_m;
    if (hi != first) {
      const double before = *(hi - 1);
      const auto run_start = std::lower_bound(first, hi, before);  // earliest index with that value
      const double err = std::abs(before - target);
      if (err < best_err) {
        best_err = err;
        best = static_cast<std::size_t>(run_start - D.begin());
      }
    }
    if (hi != D.end()) {
      const double err = std::abs(*hi - target);
      if (err < best_err) {
        best = static_cast<std::size_t>(hi - D.begin());
      }
    }
    if (best == n) {
      continue;
    }
    const Eigen::Isometry3d dT_gt = matched.gt.poses[i].T_w_b().inverse() * matched.gt.poses[best].T_w_b();
    Eigen::Isometry3d dT_est = matched.est.poses[i].T_w_b().inverse() * matched.est.poses[best].T_w_b();
    dT_est.translation() *= scale;
    const Eigen::Isometry3d dT_err = dT_gt.inverse() * dT_est;
    // rpg rotates this error into the world frame (conjugation with R_est_j); norm and angle are unchanged.
    const double t_err = dT_err.translation().norm();
    const double r_err_deg = angle_rad(Eigen::Quaterniond(dT_err.linear())) * kRadToDeg;
    r.translation_pct.push_back(t_err / distance_m * 100.0);
    r.rotation_deg_per_m.push_back(r_err_deg / distance_m);
  }
  r.pairs = r.translation_pct.size();
  r.translation_pct_stats = compute_statistics(r.translation_pct);
  r.rotation_deg_per_m_stats = compute_statistics(r.rotation_deg_per_m);
  return r;
}

std::vector<double> default_rpe_distances_m(double length_m, const std::vector<double>& fractions) {
  std::vector<double> d;
  for (double f : fractions) {
    // Truncation to 2 decimals as rpg's Trajectory.truncate(pct * length, 2).
    const double value = std::trunc(f * length_m * 100.0) / 100.0;
    if (value > 0.0) {
      d.push_back(value);
    }
  }
  return d;
}

}  // namespace vio::core
