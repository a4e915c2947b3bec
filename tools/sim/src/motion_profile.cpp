#include "vio/tools/sim/motion_profile.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

#include "vio/tools/sim/gaussian_rng.hpp"

namespace vio::tools {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kSampleDt = 0.01;  // 100 Hz pose samples
constexpr double kRestS = 1.0;      // every profile starts at rest (static initialisation)

// R_w_i from the attitude of a vehicle frame (x forward, y left, z up; R = Rz(yaw) Ry(pitch) Rx(roll))
// and the body mounting (body x = up, body y = right, body z = forward).
Eigen::Quaterniond body_attitude(double yaw, double pitch, double roll) {
  const Eigen::Matrix3d R_w_v = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                                 Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                                 Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                                    .toRotationMatrix();
  Eigen::Matrix3d R_v_i;
  R_v_i.col(0) = Eigen::Vector3d::UnitZ();   // body x = up
  R_v_i.col(1) = -Eigen::Vector3d::UnitY();  // body y = right
  R_v_i.col(2) = Eigen::Vector3d::UnitX();   // body z = forward
  return Eigen::Quaterniond(R_w_v * R_v_i).normalized();
}

void push_pose(MotionProfile& m, double t_s, const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  core::StampedPose s;
  s.t_ns = static_cast<int64_t>(std::llround(t_s * 1e9));
  s.position_m = p;
  s.orientation = q;
  m.poses.push_back(s);
}

// Smooth 0 -> 1 over x in [0, 1] (cosine ramp).
double ramp(double x) { return 0.5 * (1.0 - std::cos(kPi * std::clamp(x, 0.0, 1.0))); }

// --- corridor ----------------------------------------------------------------------------------
// A sequence of motion primitives integrated as a unicycle (x' = v cos yaw, y' = v sin yaw).
struct Primitive {
  enum class Kind { pause, drive, turn } kind;
  double duration_s;
  double amount;  // drive: cruise speed (m/s); turn: yaw change (rad)
  double ramp_s;  // drive: speed ramp at each end
};

MotionProfile corridor(double duration_s, GaussianRng& rng) {
  MotionProfile m;
  m.name = "corridor";
  m.layout.indoor = true;
  m.layout.wall_margin_m = 1.1;  // corridor 2.2 m wide, robot on its centre line
  m.layout.box_density_per_m2 = 0.0;
  const double length_x = rng.uniform(14.0, 22.0), length_y = rng.uniform(7.0, 11.0);
  const double speed = 0.8, ramp_s = 1.5;
  std::vector<Primitive> plan{{Primitive::Kind::pause, kRestS, 0.0, 0.0}};
  double planned = kRestS;
  for (int side = 0; planned < duration_s + 5.0; ++side) {
    const double length = (side % 2 == 0) ? length_x : length_y;
    // Straight run, sometimes interrupted by a stop (a person crossing, a door).
    double left = length;
    if (rng.uniform() < 0.5) {
      const double first = length * rng.uniform(0.3, 0.7);
      const double cruise = (first - speed * ramp_s) / speed;
      plan.push_back({Primitive::Kind::drive, 2.0 * ramp_s + cruise, speed, ramp_s});
      const double pause_s = rng.uniform(1.0, 3.0);
      plan.push_back({Primitive::Kind::pause, pause_s, 0.0, 0.0});
      planned += 2.0 * ramp_s + cruise + pause_s;
      left = length - first;
    }
    const double cruise = (left - speed * ramp_s) / speed;
    plan.push_back({Primitive::Kind::drive, 2.0 * ramp_s + cruise, speed, ramp_s});
    const double pause_s = rng.uniform(0.5, 1.5);
    plan.push_back({Primitive::Kind::pause, pause_s, 0.0, 0.0});
    plan.push_back({Primitive::Kind::turn, 3.0, kPi / 2.0, 0.0});  // left turn in place
    planned += 2.0 * ramp_s + cruise + pause_s + 3.0;
  }
  // The distance covered by a drive primitive: cruise*v + 2 ramps of v*ramp/2 each = length exactly.
  const double camera_height = 0.35;
  double x = 0.0, y = 0.0, yaw = 0.0, t = 0.0;
  constexpr int kSub = 10;  // integrate at 1 kHz
  const double h = kSampleDt / kSub;
  push_pose(m, 0.0, {x, y, camera_height}, body_attitude(yaw, 0.0, 0.0));
  for (const Primitive& p : plan) {
    const int steps = static_cast<int>(std::llround(p.duration_s / kSampleDt));
    for (int k = 0; k < steps; ++k) {
      for (int s = 0; s < kSub; ++s) {
        const double tau = (k * kSub + s + 0.5) * h;  // midpoint rule
        double v = 0.0, yaw_rate = 0.0;
        if (p.kind == Primitive::Kind::drive) {
          const double up = ramp(tau / p.ramp_s), down = ramp((p.duration_s - tau) / p.ramp_s);
          v = p.amount * std::min(up, down);
        } else if (p.kind == Primitive::Kind::turn) {
          // yaw(tau) = amount * ramp(tau / T) -> rate = amount * pi/(2T) sin(pi tau / T)
          yaw_rate = p.amount * kPi / (2.0 * p.duration_s) * std::sin(kPi * tau / p.duration_s);
        }
        x += h * v * std::cos(yaw);
        y += h * v * std::sin(yaw);
        yaw += h * yaw_rate;
      }
      t += kSampleDt;
      push_pose(m, t, {x, y, camera_height}, body_attitude(yaw, 0.0, 0.0));
    }
  }
  // The loop's inner block: the inner wall of the corridor, 1.1 m from the centre line.
  m.layout.structure.push_back({Eigen::Vector3d(1.1, 1.1, -0.1), Eigen::Vector3d(length_x - 1.1, length_y - 1.1, 3.0)});
  return m;
}

// --- yard and handheld: follow a closed planar curve by arc length ---------------------------------
struct ArcPath {
  std::vector<Eigen::Vector2d> points;  // closed: last point connects to the first
  std::vector<double> s;                // cumulative arc length at each point; s.back() = loop length

  void finish() {
    s.assign(points.size() + 1, 0.0);
    for (std::size_t k = 0; k < points.size(); ++k) {
      s[k + 1] = s[k] + (points[(k + 1) % points.size()] - points[k]).norm();
    }
  }
  double length() const { return s.back(); }
  Eigen::Vector2d at(double arc) const {
    arc = std::fmod(arc, length());
    if (arc < 0.0) arc += length();
    const auto it = std::upper_bound(s.begin(), s.end(), arc);
    const std::size_t k = static_cast<std::size_t>(std::max<std::ptrdiff_t>(it - s.begin() - 1, 0));
    const double f = (arc - s[k]) / std::max(s[k + 1] - s[k], 1e-12);
    return (1.0 - f) * points[k] + f * points[(k + 1) % points.size()];
  }
};

ArcPath rounded_rectangle(double w, double h, double r, Eigen::Vector2d offset) {
  ArcPath p;
  const Eigen::Vector2d centres[4] = {{w - r, r}, {w - r, h - r}, {r, h - r}, {r, r}};
  for (int c = 0; c < 4; ++c) {
    const double a0 = -kPi / 2.0 + c * kPi / 2.0;
    for (int k = 0; k <= 40; ++k) {
      const double a = a0 + (kPi / 2.0) * k / 40.0;
      p.points.push_back(offset + centres[c] + r * Eigen::Vector2d(std::cos(a), std::sin(a)));
    }
  }
  p.finish();
  return p;
}

MotionProfile yard(double duration_s, GaussianRng& rng) {
  MotionProfile m;
  m.name = "yard";
  m.layout.indoor = false;
  m.layout.wall_margin_m = 7.0;  // the yard fence
  m.layout.box_density_per_m2 = 0.03;
  m.layout.box_clearance_m = 1.5;
  const double w = rng.uniform(26.0, 34.0), h = rng.uniform(16.0, 22.0);
  const double v_max = 1.4, a_lat_max = 0.6, accel = 0.4;
  // Lanes: each lap runs a slightly different rounded rectangle (inspection loops).
  std::vector<ArcPath> laps;
  for (int k = 0; k < 8; ++k) {
    const double shrink = rng.uniform(-1.0, 1.0);
    laps.push_back(rounded_rectangle(w - 2.0 * shrink, h - 2.0 * shrink, 4.0 + rng.uniform(0.0, 1.5),
                                     Eigen::Vector2d(shrink, shrink)));
  }
  const double bump_phase = rng.uniform(0.0, 2.0 * kPi);
  double arc = 0.0, v = 0.0, t = 0.0;
  std::size_t lap = 0;
  auto ground_z = [&](const Eigen::Vector2d& xy) {  // gravel / uneven ground
    return 0.04 * std::sin(0.9 * xy.x() + bump_phase) * std::cos(0.7 * xy.y()) + 0.02 * std::sin(2.3 * xy.x() + 1.7 * xy.y());
  };
  const double mast = 0.9;  // camera height above ground
  while (t <= duration_s + 5.0) {
    const ArcPath& path = laps[lap % laps.size()];
    const Eigen::Vector2d p0 = path.at(arc), p1 = path.at(arc + 0.5), pm = path.at(arc - 0.5);
    // Curvature from three points 0.5 m apart: kappa = |heading change| / arc.
    const double h0 = std::atan2(p1.y() - p0.y(), p1.x() - p0.x()), hm = std::atan2(p0.y() - pm.y(), p0.x() - pm.x());
    double dh = std::remainder(h0 - hm, 2.0 * kPi);
    const double kappa = std::abs(dh) / 0.5;
    const double v_target = (t < kRestS) ? 0.0 : std::min(v_max, std::sqrt(a_lat_max / std::max(kappa, 1e-3)));
    v += std::clamp(v_target - v, -accel * kSampleDt, accel * kSampleDt);
    const Eigen::Vector2d fwd = (p1 - pm).normalized();
    const double yaw = std::atan2(fwd.y(), fwd.x());
    const Eigen::Vector2d left(-fwd.y(), fwd.x());
    const double z = ground_z(p0);
    const double pitch = -std::atan((ground_z(p0 + 0.3 * fwd) - ground_z(p0 - 0.3 * fwd)) / 0.6);
    const double roll = std::atan((ground_z(p0 + 0.3 * left) - ground_z(p0 - 0.3 * left)) / 0.6);
    push_pose(m, t, Eigen::Vector3d(p0.x(), p0.y(), z + mast), body_attitude(yaw, pitch, roll));
    arc += v * kSampleDt;
    if (arc >= path.length()) {
      arc -= path.length();
      ++lap;
    }
    t += kSampleDt;
  }
  return m;
}

MotionProfile handheld(double duration_s, GaussianRng& rng) {
  MotionProfile m;
  m.name = "handheld";
  m.layout.indoor = true;
  m.layout.wall_margin_m = 2.5;
  m.layout.box_density_per_m2 = 0.06;
  m.layout.box_clearance_m = 0.9;
  // Figure-eight (lemniscate of Gerono) through a room, 9 x 6 m.
  const double a = rng.uniform(4.0, 5.0), b = rng.uniform(2.5, 3.2);
  ArcPath path;
  for (int k = 0; k < 400; ++k) {
    const double th = 2.0 * kPi * k / 400.0;
    path.points.emplace_back(a * std::sin(th), b * std::sin(th) * std::cos(th));
  }
  path.finish();
  const double step_hz = rng.uniform(1.7, 2.0), walk_mps = rng.uniform(0.9, 1.2);
  const double look_phase = rng.uniform(0.0, 2.0 * kPi);
  double arc = 0.0, v = 0.0, t = 0.0;
  while (t <= duration_s + 5.0) {
    const double v_target = (t < kRestS) ? 0.0 : walk_mps;
    v += std::clamp(v_target - v, -0.5 * kSampleDt, 0.5 * kSampleDt);
    const double gait = std::min(v / walk_mps, 1.0);  // bob and sway grow with walking speed
    const Eigen::Vector2d p0 = path.at(arc), p1 = path.at(arc + 0.4), pm = path.at(arc - 0.4);
    const Eigen::Vector2d fwd = (p1 - pm).normalized();
    const Eigen::Vector2d left(-fwd.y(), fwd.x());
    const double phase = 2.0 * kPi * step_hz * t;
    // Vertical bob at the step frequency, lateral sway at half of it (one sway per stride).
    const double bob = 0.025 * gait * std::sin(phase);
    const double sway = 0.02 * gait * std::sin(0.5 * phase);
    const Eigen::Vector2d xy = p0 + sway * left;
    const double yaw = std::atan2(fwd.y(), fwd.x()) + 0.30 * std::sin(2.0 * kPi * 0.11 * t + look_phase) +
                       0.02 * gait * std::sin(0.5 * phase);
    const double pitch = 0.10 * std::sin(2.0 * kPi * 0.07 * t) + 0.015 * gait * std::sin(phase + 0.6);
    const double roll = 0.03 * gait * std::sin(0.5 * phase + 0.3) + 0.02 * std::sin(2.0 * kPi * 0.05 * t);
    push_pose(m, t, Eigen::Vector3d(xy.x(), xy.y(), 1.45 + bob), body_attitude(yaw, pitch, roll));
    arc += v * kSampleDt;
    t += kSampleDt;
  }
  return m;
}

}  // namespace

MotionProfile make_motion_profile(std::string_view name, double duration_s, uint64_t seed) {
  if (!(duration_s > 0.0) || !std::isfinite(duration_s)) {
    throw std::invalid_argument("profile '" + std::string(name) + "': duration " + std::to_string(duration_s) +
                                " s; expected a positive number of seconds");
  }
  GaussianRng rng(seed);
  if (name == "corridor") return corridor(duration_s, rng);
  if (name == "yard") return yard(duration_s, rng);
  if (name == "handheld") return handheld(duration_s, rng);
  throw std::invalid_argument("--profile '" + std::string(name) + "': unknown; expected one of " +
                              std::string(kProfileNames));
}

}  // namespace vio::tools
