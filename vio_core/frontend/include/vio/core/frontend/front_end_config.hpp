#pragma once
// Tuning of the visual front end. Defaults are for 752x480 EuRoC-like images at 20 Hz (the values
// VINS-Mono's feature_tracker and Basalt's patch tracker use at that resolution, rounded).
#include <cstddef>

namespace vio::core {

enum class IlluminationNormalization {
  kNone,
  kClahe,              // contrast-limited adaptive histogram equalisation (Zuiderveld, Graphics Gems IV, 1994)
  kHistogramEqualize,  // global histogram equalisation
};

struct IlluminationConfig {
  IlluminationNormalization mode = IlluminationNormalization::kClahe;
  double clahe_clip_limit = 3.0;  // OpenCV's clipLimit: histogram bins clipped at this multiple of the mean
  int clahe_tiles = 8;            // tiles per image side
};

struct FeatureDetectorConfig {
  std::size_t max_features = 150;
  int grid_cols = 8;                    // detection cells; 8x5 cells of 94x96 px on 752x480
  int grid_rows = 5;
  int min_distance_px = 20;             // between any two features (new or tracked)
  int border_px = 10;                   // no features this close to the image edge
  // Shi-Tomasi score = min eigenvalue of the 3x3 structure tensor (Shi & Tomasi, CVPR 1994), on
  // OpenCV's normalised scale (image in [0, 1] per 255 DN). A corner must exceed both the absolute
  // floor (rejects sensor noise in flat or dark regions) and quality * the best score of its cell.
  double min_score = 2e-4;
  double quality = 0.02;
};

struct KltConfig {
  int window_px = 21;          // Lucas-Kanade window side (odd)
  // Levels above the base image. 2, not VINS-Mono's 3: with the gyro-predicted initial guess the
  // residual motion is translation-induced (<~10 px/frame at 20 Hz), well inside the +-40 px a
  // 21 px window at 1/4 scale captures; the third level cost ~1 ms/frame (of ~8) on the moving
  // frontend_bench case and changed neither mean track length nor tracks per frame there, nor the
  // stereo matches (the stereo guess at initial_depth_m is within ~40 px down to ~1 m depth).
  int pyramid_levels = 2;
  int max_iterations = 30;
  double epsilon_px = 0.01;    // iteration stops when the update is below this
  double max_fb_error_px = 0.5;  // forward-backward round trip (Kalal et al., ICPR 2010)
  // Levels of the backward pass, which starts at the point it must return to: -1 = pyramid_levels.
  int backward_pyramid_levels = -1;
  int border_px = 5;           // tracks closer than this to the edge are dropped
  bool use_rotation_prior = true;  // initial guess from the gyro rotation between the frames
};

struct RansacConfig {
  bool enabled = true;
  double threshold_px = 1.0;    // epipolar distance (normalised distance * focal length)
  double confidence = 0.995;
  int max_iterations = 200;
  unsigned seed = 1;            // deterministic runs
};

struct StereoConfig {
  double max_epipolar_error_px = 2.0;  // cam1 point to the epipolar line of the cam0 ray
  double max_fb_error_px = 1.0;        // left -> right -> left round trip
  double initial_depth_m = 5.0;        // depth assumed for the left->right initial guess
  double min_depth_m = 0.1;            // triangulated depth must exceed this (disparity sign check)
};

struct FrontEndConfig {
  IlluminationConfig illumination;
  FeatureDetectorConfig detector;
  KltConfig klt;
  RansacConfig ransac;
  StereoConfig stereo;
  // Detection runs when fewer than this fraction of max_features are tracked (Basalt and VINS-Mono
  // refill every frame; refilling below 95 % saves the Shi-Tomasi pass on most frames of slow motion).
  double redetect_fraction = 0.95;
};

}  // namespace vio::core
