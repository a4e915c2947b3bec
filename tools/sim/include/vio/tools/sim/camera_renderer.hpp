#pragma once
// Ray-casting renderer for one camera of the rig, and the image formation that turns scene radiance
// into 8-bit pixels.
//
// Geometry: every pixel's unit bearing b_c(u, v) = unproject(u, v) through the camera model
// (vio::core::CameraModel, i.e. the real lens distortion) is computed once; a frame then costs one
// rotation d_w = R_w_c b_c and a ray cast per pixel, so the rendered image is exactly consistent with
// CameraModel::project (pixel centres at integer coordinates, OpenCV convention). Rays are culled
// per 16x16 tile against each box's bounding sphere (a cone-sphere test), so a pixel tests only the
// few boxes that can cover its tile.
//
// Image formation (per pixel, Janesick, "Photon Transfer", SPIE 2007, ch. 2):
//   DN = clamp(round(L * g(t) * V(u,v) * dn_per_radiance + sqrt(read^2 + k_shot * DN_mean) * n))
// L radiance (albedo x face shade, averaged over the exposure's sub-frames for motion blur), g(t)
// global illumination x exposure gain, V(u,v) = 1 - s (1 - cos^4 theta) natural vignetting
// (cos^4 law), n ~ N(0,1) from a Box-Muller table indexed by a per-frame xorshift32 stream
// (Marsaglia, J. Stat. Softw. 8(14), 2003) so that noise costs a few integer ops per pixel.
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core/mat.hpp>

#include "vio/core/camera/camera_calibration.hpp"
#include "vio/tools/sim/scene.hpp"

namespace vio::tools {

struct PhotometricModel {
  double exposure_s = 0.004;        // exposure time; camera stamp = mid-exposure
  double dn_per_radiance = 235.0;   // DN of albedo 1 at unit gain on the optical axis
  double vignetting = 0.35;         // s in V = 1 - s (1 - cos^4 theta); 0 disables
  double read_noise_dn = 1.2;       // read noise std (DN)
  double shot_noise_gain = 0.06;    // shot noise variance per DN of signal (DN)
  double illumination_amplitude = 0.12;  // slow relative change of the scene light
  double illumination_period_s = 17.0;
  int blur_max_subframes = 5;       // motion blur: at most this many sub-frame renders (1 = off)
  double blur_px_per_subframe = 1.5;  // one more sub-frame per this much image motion during exposure
  bool noise = true;
};

class CameraRenderer {
 public:
  // Throws std::invalid_argument when the calibration is unusable (see core::CameraModel).
  CameraRenderer(const core::CameraCalibration& calibration, const Scene& scene, const PhotometricModel& photometric);

  int width_px() const { return width_; }
  int height_px() const { return height_; }
  std::size_t pixel_count() const { return static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_); }

  // accum[pixel] += weight * radiance seen along that pixel's ray from camera pose T_w_c.
  // accum must hold pixel_count() values.
  void accumulate(const Eigen::Isometry3d& T_w_c, float weight, std::vector<float>& accum);

  // Turns radiance into an 8-bit image (CV_8UC1, width x height). `frame_seed` selects the noise.
  void develop(const std::vector<float>& radiance, double gain, uint64_t frame_seed, cv::Mat& out) const;

  // Pixel bearing of the look-up table (unit vector in the camera frame), and whether the camera
  // model could invert that pixel.
  const Eigen::Vector3f& bearing(int u, int v) const { return bearing_[index(u, v)]; }
  bool valid(int u, int v) const { return valid_[index(u, v)] != 0; }

  static constexpr int kTile = 16;

 private:
  std::size_t index(int u, int v) const {
    return static_cast<std::size_t>(v) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(u);
  }
  const Scene* scene_;
  PhotometricModel photometric_;
  int width_ = 0, height_ = 0;
  std::vector<Eigen::Vector3f> bearing_;
  std::vector<uint8_t> valid_;
  std::vector<float> pixel_angle_rad_;  // angular size of the pixel (mip-map level selection)
  std::vector<float> vignette_;
  // Tiles: cone (axis, cos/sin of half angle) in the camera frame, and per-frame candidate boxes.
  int tiles_x_ = 0, tiles_y_ = 0;
  std::vector<Eigen::Vector3f> tile_axis_;
  std::vector<float> tile_cos_, tile_sin_;
  std::vector<uint16_t> tile_boxes_;  // tiles x box count
  std::vector<uint16_t> tile_count_;
  std::vector<float> gauss_table_;     // 65536 standard normal samples
  std::vector<float> noise_sigma_;     // noise std per mean DN 0..255
};

}  // namespace vio::tools
