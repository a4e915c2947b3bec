#include "vio/tools/sim/se3_spline.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "vio/tools/sim/so3.hpp"

namespace vio::tools {
namespace {

// Cumulative basis b~_1..3 and its first two derivatives w.r.t. u (rows of C above, column 0 dropped:
// b~_0 = 1 always).
struct Basis {
  double b[3];
  double db[3];
  double ddb[3];
};

Basis cumulative_basis(double u) {
  const double u2 = u * u, u3 = u2 * u;
  Basis B{};
  B.b[0] = (5.0 + 3.0 * u - 3.0 * u2 + u3) / 6.0;
  B.b[1] = (1.0 + 3.0 * u + 3.0 * u2 - 2.0 * u3) / 6.0;
  B.b[2] = u3 / 6.0;
  B.db[0] = (3.0 - 6.0 * u + 3.0 * u2) / 6.0;
  B.db[1] = (3.0 + 6.0 * u - 6.0 * u2) / 6.0;
  B.db[2] = 3.0 * u2 / 6.0;
  B.ddb[0] = (-6.0 + 6.0 * u) / 6.0;
  B.ddb[1] = (6.0 - 12.0 * u) / 6.0;
  B.ddb[2] = 6.0 * u / 6.0;
  return B;
}

// Pose at time t of a stamped pose list by linear / spherical-linear interpolation (clamped at ends).
core::StampedPose interpolate(const std::vector<core::StampedPose>& poses, int64_t t_ns) {
  if (t_ns <= poses.front().t_ns) return poses.front();
  if (t_ns >= poses.back().t_ns) return poses.back();
  const auto it = std::upper_bound(poses.begin(), poses.end(), t_ns,
                                   [](int64_t t, const core::StampedPose& p) { return t < p.t_ns; });
  const core::StampedPose& b = *it;
  const core::StampedPose& a = *(it - 1);
  const double s = static_cast<double>(t_ns - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
  core::StampedPose out;
  out.t_ns = t_ns;
  out.position_m = (1.0 - s) * a.position_m + s * b.position_m;
  out.orientation = a.orientation.slerp(s, b.orientation).normalized();
  return out;
}

}  // namespace

Se3Spline::Se3Spline(int64_t t0_ns, double knot_dt_s, std::vector<Eigen::Quaterniond> q_w_i,
                     std::vector<Eigen::Vector3d> p_w_i)
    : t0_ns_(t0_ns), dt_s_(knot_dt_s), q_(std::move(q_w_i)), p_(std::move(p_w_i)) {
  if (!(knot_dt_s > 0.0) || !std::isfinite(knot_dt_s)) {
    throw std::invalid_argument("spline: knot spacing " + std::to_string(knot_dt_s) + " s; expected a positive number");
  }
  if (q_.size() != p_.size() || q_.size() < 4) {
    throw std::invalid_argument("spline: " + std::to_string(q_.size()) + " rotations and " + std::to_string(p_.size()) +
                                " positions; expected equal counts of at least 4 control points");
  }
  d_.assign(q_.size(), Eigen::Vector3d::Zero());
  for (std::size_t k = 0; k < q_.size(); ++k) {
    q_[k].normalize();
    if (k > 0) d_[k] = so3_log(q_[k - 1].conjugate() * q_[k]);
  }
}

Se3Spline Se3Spline::fit(const std::vector<core::StampedPose>& poses, double knot_dt_s, double smooth_half_window_s) {
  if (poses.size() < 2) throw std::invalid_argument("spline fit: fewer than 2 poses");
  if (!(knot_dt_s > 0.0)) throw std::invalid_argument("spline fit: knot spacing must be positive");
  const auto dt_ns = static_cast<int64_t>(std::llround(knot_dt_s * 1e9));
  const int64_t span_ns = poses.back().t_ns - poses.front().t_ns;
  const int64_t segments = span_ns / dt_ns;
  if (segments < 1) {
    throw std::invalid_argument("spline fit: the poses span " + std::to_string(static_cast<double>(span_ns) * 1e-9) +
                                " s; expected at least one knot spacing (" + std::to_string(knot_dt_s) + " s)");
  }
  const auto n = static_cast<std::size_t>(segments + 3);
  std::vector<Eigen::Quaterniond> q(n);
  std::vector<Eigen::Vector3d> p(n);
  const auto window_ns = static_cast<int64_t>(std::llround(smooth_half_window_s * 1e9));
  for (std::size_t k = 0; k < n; ++k) {
    const int64_t t = poses.front().t_ns + (static_cast<int64_t>(k) - 1) * dt_ns;
    const core::StampedPose centre = interpolate(poses, t);
    if (window_ns <= 0) {
      q[k] = centre.orientation;
      p[k] = centre.position_m;
      continue;
    }
    // Window mean: positions arithmetically, rotations as the mean tangent vector about the centre
    // (first Gauss-Newton step of the Karcher mean; exact enough for a few-degree window).
    constexpr int kSamples = 9;
    Eigen::Vector3d p_sum = Eigen::Vector3d::Zero();
    Eigen::Vector3d phi_sum = Eigen::Vector3d::Zero();
    for (int s = 0; s < kSamples; ++s) {
      const int64_t ts = t - window_ns + (2 * window_ns * s) / (kSamples - 1);
      const core::StampedPose sp = interpolate(poses, ts);
      p_sum += sp.position_m;
      phi_sum += so3_log(centre.orientation.conjugate() * sp.orientation);
    }
    p[k] = p_sum / kSamples;
    q[k] = (centre.orientation * so3_exp(phi_sum / kSamples)).normalized();
  }
  return Se3Spline(poses.front().t_ns, static_cast<double>(dt_ns) * 1e-9, std::move(q), std::move(p));
}

int64_t Se3Spline::t_end_ns() const {
  return t0_ns_ + static_cast<int64_t>(std::llround(static_cast<double>(q_.size() - 3) * dt_s_ * 1e9));
}

void Se3Spline::locate(int64_t t_ns, std::size_t& i, double& u) const {
  if (t_ns < t0_ns_ || t_ns > t_end_ns()) {
    throw std::out_of_range("spline: time " + std::to_string(t_ns) + " ns outside [" + std::to_string(t0_ns_) + ", " +
                            std::to_string(t_end_ns()) + "] ns");
  }
  const double s = static_cast<double>(t_ns - t0_ns_) * 1e-9 / dt_s_;
  auto seg = static_cast<std::size_t>(std::floor(s));
  seg = std::min(seg, q_.size() - 4);  // t_end itself: last segment at u = 1
  i = seg;
  u = s - static_cast<double>(seg);
}

Eigen::Isometry3d Se3Spline::pose(int64_t t_ns) const {
  std::size_t i = 0;
  double u = 0.0;
  locate(t_ns, i, u);
  const Basis B = cumulative_basis(u);
  Eigen::Quaterniond q = q_[i];
  Eigen::Vector3d p = p_[i];
  for (int j = 0; j < 3; ++j) {
    const std::size_t k = i + static_cast<std::size_t>(j) + 1;
    q = q * so3_exp(B.b[j] * d_[k]);
    p += B.b[j] * (p_[k] - p_[k - 1]);
  }
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = q.normalized().toRotationMatrix();
  T.translation() = p;
  return T;
}

BodyState Se3Spline::evaluate(int64_t t_ns) const {
  std::size_t i = 0;
  double u = 0.0;
  locate(t_ns, i, u);
  const Basis B = cumulative_basis(u);
  const double inv_dt = 1.0 / dt_s_;
  BodyState s;
  s.t_ns = t_ns;
  Eigen::Quaterniond q = q_[i];
  Eigen::Vector3d p = p_[i], v = Eigen::Vector3d::Zero(), a = Eigen::Vector3d::Zero();
  Eigen::Vector3d omega = Eigen::Vector3d::Zero();
  for (int j = 0; j < 3; ++j) {
    const std::size_t k = i + static_cast<std::size_t>(j) + 1;
    const Eigen::Vector3d dp = p_[k] - p_[k - 1];
    p += B.b[j] * dp;
    v += (B.db[j] * inv_dt) * dp;
    a += (B.ddb[j] * inv_dt * inv_dt) * dp;
    const Eigen::Quaterniond A = so3_exp(B.b[j] * d_[k]);
    q = q * A;
    omega = A.conjugate() * omega + (B.db[j] * inv_dt) * d_[k];
  }
  s.q_w_i = q.normalized();
  s.p_w_i_m = p;
  s.v_w_mps = v;
  s.a_w_mps2 = a;
  s.omega_i_rps = omega;
  return s;
}

}  // namespace vio::tools
