#pragma once
// A landmark of the sliding window: one feature track, anchored in the first window frame that saw
// it (its host), parametrised by inverse depth along the host observation's bearing
// (inverse_depth_reprojection.hpp). Fixed capacity: the observations of at most kMaxObservations
// (frame, camera) pairs, so the smoother's landmark store is allocated once.
#include <array>
#include <cstdint>

#include <Eigen/Core>

namespace vio::core {

inline constexpr int kMaxWindowFrames = 16;
inline constexpr int kMaxObservations = 2 * kMaxWindowFrames;  // cam0 + cam1 in every frame

struct LandmarkObservation {
  int frame = 0;         // index in the window (kept up to date when frames leave)
  int camera = 0;        // 0 or 1
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();  // undistorted normalised coordinates
};

struct Landmark {
  uint64_t id = 0;       // the front end's track id
  int host = 0;          // window index of the anchor frame (its camera-0 observation defines bearing)
  Eigen::Vector3d bearing_h = Eigen::Vector3d::UnitZ();  // (x, y, 1) in the host camera 0
  double rho = 0.0;      // inverse depth along bearing_h, 1/m
  bool active = false;   // triangulated and part of the optimisation
  int observation_count = 0;
  std::array<LandmarkObservation, kMaxObservations> observations;

  bool add_observation(int frame, int camera, const Eigen::Vector2d& xy) {
    if (observation_count >= kMaxObservations) return false;
    observations[static_cast<std::size_t>(observation_count++)] = {frame, camera, xy};
    return true;
  }
};

}  // namespace vio::core
