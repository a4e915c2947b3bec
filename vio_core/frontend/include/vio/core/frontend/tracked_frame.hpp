#pragma once
// What the visual front end hands the smoother for one camera instant: plain data, no OpenCV types,
// so the back end depends on Eigen only. One entry per feature track alive in this frame.
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace vio::core {

struct StereoObservation {
  bool valid = false;
  Eigen::Vector2d uv_px = Eigen::Vector2d::Zero();      // pixel in cam1 (distorted image)
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();         // undistorted normalised in cam1, z = 1
  double epipolar_error_px = 0.0;                       // distance to the epipolar line of cam0's ray
};

struct TrackedFeature {
  uint64_t id = 0;                                   // stable over the track's lifetime, never reused
  Eigen::Vector2d uv_px = Eigen::Vector2d::Zero();   // pixel in cam0 (distorted image)
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();      // undistorted normalised coordinates, z = 1
  Eigen::Vector3d bearing_c = Eigen::Vector3d::UnitZ();  // unit bearing in cam0
  int track_length = 1;                              // frames this id has been observed in, this one included
  StereoObservation right;                           // cam1 observation, valid when stereo matched
};

// Counters of the steps that produced the frame (diagnostics, and what the tests check).
struct FrontEndStats {
  std::size_t previous = 0;          // features of the previous frame
  std::size_t klt_tracked = 0;       // KLT converged, inside the image
  std::size_t fb_rejected = 0;       // forward-backward error too large
  std::size_t border_rejected = 0;   // left the image (minus the border)
  std::size_t ransac_outliers = 0;   // off the epipolar geometry of the RANSAC model
  std::size_t tracked = 0;           // tracks continued into this frame
  std::size_t detected = 0;          // new features started in this frame
  std::size_t stereo_attempted = 0;
  std::size_t stereo_matched = 0;
};

struct TrackedFrame {
  int64_t t_ns = 0;
  std::vector<TrackedFeature> features;
  FrontEndStats stats;
};

}  // namespace vio::core
