#pragma once
// Built-in motions (`--profile`) and the layout hints that go with them. Each profile yields body
// (IMU) poses at 100 Hz that Se3Spline::fit turns into the continuous motion. Body axes follow the
// EuRoC VI-sensor mounting: body x up, body z forward (cam0's optical axis), body y right.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "vio/core/trajectory/trajectory.hpp"
#include "vio/tools/sim/scene.hpp"

namespace vio::tools {

struct MotionProfile {
  std::string name;
  std::vector<core::StampedPose> poses;  // T_w_i, starting at t_ns = 0
  SceneLayout layout;                    // how the scene around this motion looks
};

// `corridor`: wheeled ground robot in a rectangular corridor loop; planar, nonholonomic (velocity
// along the heading), long straight runs with stops, turns in place at the corners.
// `yard`: outdoor robot lapping a substation yard (rounded-rectangle lanes, gravel bumps, no ceiling).
// `handheld`: a person walking a figure-eight through a room; step bob, sway and looking around.
// duration_s is the length of motion produced (plus a margin for the spline). Throws
// std::invalid_argument naming the profile and the accepted names.
MotionProfile make_motion_profile(std::string_view name, double duration_s, uint64_t seed);

inline constexpr std::string_view kProfileNames = "corridor, yard, handheld";

}  // namespace vio::tools
