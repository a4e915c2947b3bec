#include "vio/tools/sim/camera_renderer.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "vio/core/camera/camera_model.hpp"
#include "vio/tools/sim/gaussian_rng.hpp"

namespace vio::tools {
namespace {

// log2(x) for x > 0 to ~0.01: exponent from the IEEE-754 bits plus a quadratic fit of log2(1 + m)
// on the mantissa. Selecting a mip level needs no more, and std::log2 per pixel would cost ~10 %.
inline float fast_log2(float x) {
  const auto bits = std::bit_cast<uint32_t>(x);
  const float e = static_cast<float>(static_cast<int>((bits >> 23) & 0xFFu) - 127);
  const float m = std::bit_cast<float>((bits & 0x007FFFFFu) | 0x3F800000u) - 1.0f;  // [0, 1)
  return e + m * (1.3465557f - 0.34655572f * m);
}

}  // namespace

CameraRenderer::CameraRenderer(const core::CameraCalibration& calibration, const Scene& scene,
                               const PhotometricModel& photometric)
    : scene_(&scene), photometric_(photometric) {
  const core::CameraModel model(calibration);
  width_ = model.width_px();
  height_ = model.height_px();
  if (scene.boxes.size() > std::numeric_limits<uint16_t>::max()) throw std::invalid_argument("renderer: too many boxes");
  bearing_.resize(pixel_count());
  valid_.resize(pixel_count());
  pixel_angle_rad_.resize(pixel_count());
  vignette_.resize(pixel_count());
  for (int v = 0; v < height_; ++v) {
    for (int u = 0; u < width_; ++u) {
      bool ok = false;
      const Eigen::Vector3d b = model.unproject(Eigen::Vector2d(u, v), &ok);
      bool ok_next = false;
      const Eigen::Vector3d b1 = model.unproject(Eigen::Vector2d(u + 1, v), &ok_next);
      const std::size_t i = index(u, v);
      valid_[i] = (ok && b.allFinite() && b.z() > 0.0) ? 1 : 0;
      bearing_[i] = valid_[i] ? Eigen::Vector3f(b.cast<float>()) : Eigen::Vector3f::UnitZ();
      const double ang = (ok_next && b1.allFinite()) ? std::acos(std::clamp(b.dot(b1), -1.0, 1.0)) : 1.0 / model.fx();
      pixel_angle_rad_[i] = static_cast<float>(ang);
      const double c2 = b.z() * b.z();
      vignette_[i] = static_cast<float>(1.0 - photometric.vignetting * (1.0 - c2 * c2));
    }
  }
  tiles_x_ = (width_ + kTile - 1) / kTile;
  tiles_y_ = (height_ + kTile - 1) / kTile;
  const auto n_tiles = static_cast<std::size_t>(tiles_x_ * tiles_y_);
  tile_axis_.resize(n_tiles);
  tile_cos_.resize(n_tiles);
  tile_sin_.resize(n_tiles);
  for (int ty = 0; ty < tiles_y_; ++ty) {
    for (int tx = 0; tx < tiles_x_; ++tx) {
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      const int u1 = std::min(width_, (tx + 1) * kTile), v1 = std::min(height_, (ty + 1) * kTile);
      for (int v = ty * kTile; v < v1; ++v)
        for (int u = tx * kTile; u < u1; ++u) sum += bearing_[index(u, v)].cast<double>();
      const Eigen::Vector3d axis = sum.normalized();
      double half = 0.0;
      for (int v = ty * kTile; v < v1; ++v)
        for (int u = tx * kTile; u < u1; ++u)
          half = std::max(half, std::acos(std::clamp(axis.dot(bearing_[index(u, v)].cast<double>()), -1.0, 1.0)));
      half += 1e-3;  // float rounding of the bearings
      const auto t = static_cast<std::size_t>(ty * tiles_x_ + tx);
      tile_axis_[t] = axis.cast<float>();
      tile_cos_[t] = static_cast<float>(std::cos(half));
      tile_sin_[t] = static_cast<float>(std::sin(half));
    }
  }
  tile_boxes_.resize(n_tiles * std::max<std::size_t>(1, scene.boxes.size()));
  tile_count_.resize(n_tiles);
  // Fixed noise table: Box-Muller samples, identical for every run (the per-frame stream picks them).
  GaussianRng rng(0x5EED5EEDULL);
  gauss_table_.resize(1u << 16);
  for (float& g : gauss_table_) g = static_cast<float>(rng.normal());
  noise_sigma_.resize(256);
  for (std::size_t dn = 0; dn < noise_sigma_.size(); ++dn) {
    const double var = photometric.read_noise_dn * photometric.read_noise_dn + photometric.shot_noise_gain * static_cast<double>(dn);
    noise_sigma_[dn] = static_cast<float>(std::sqrt(var));
  }
}

void CameraRenderer::accumulate(const Eigen::Isometry3d& T_w_c, float weight, std::vector<float>& accum) {
  if (accum.size() != pixel_count()) throw std::invalid_argument("renderer: accumulation buffer has the wrong size");
  const Scene& sc = *scene_;
  const Eigen::Matrix3f R = T_w_c.linear().cast<float>();
  const Eigen::Vector3f o = T_w_c.translation().cast<float>();
  const std::size_t n_boxes = sc.boxes.size();

  // Per-frame box data relative to the camera centre, and the tile lists.
  struct BoxRel {
    Eigen::Vector3f lo, hi;
  };
  thread_local std::vector<BoxRel> rel;
  rel.resize(n_boxes);
  const Eigen::Matrix3f Rt = R.transpose();
  std::fill(tile_count_.begin(), tile_count_.end(), uint16_t{0});
  for (std::size_t b = 0; b < n_boxes; ++b) {
    const SceneBox& box = sc.boxes[b];
    rel[b] = {box.min_m - o, box.max_m - o};
    const Eigen::Vector3f c_c = Rt * (0.5f * (rel[b].lo + rel[b].hi));
    const float radius = 0.5f * (box.max_m - box.min_m).norm();
    const float dist = c_c.norm();
    const bool everywhere = dist <= radius * 1.001f;
    float cos_a = 0.0f, sin_a = 1.0f;
    Eigen::Vector3f dir = Eigen::Vector3f::UnitZ();
    if (!everywhere) {
      dir = c_c / dist;
      sin_a = radius / dist;
      cos_a = std::sqrt(std::max(0.0f, 1.0f - sin_a * sin_a));
    }
    for (std::size_t t = 0; t < tile_axis_.size(); ++t) {
      bool hit = everywhere;
      if (!hit) {
        // angle(axis, dir) <= half + a  <=>  cos(angle) >= cos(half + a) (when half + a < pi).
        const float cos_sum = tile_cos_[t] * cos_a - tile_sin_[t] * sin_a;
        const bool wide = tile_cos_[t] * sin_a + tile_sin_[t] * cos_a < 0.0f && cos_sum < 0.0f;  // half + a > pi
        hit = wide || tile_axis_[t].dot(dir) >= cos_sum;
      }
      if (hit) tile_boxes_[t * n_boxes + tile_count_[t]++] = static_cast<uint16_t>(b);
    }
  }
  const Eigen::Vector3f room_lo = sc.room.min_m - o, room_hi = sc.room.max_m - o;
  const bool have_dots = !sc.dots.empty();

  for (int ty = 0; ty < tiles_y_; ++ty) {
    for (int tx = 0; tx < tiles_x_; ++tx) {
      const auto t = static_cast<std::size_t>(ty * tiles_x_ + tx);
      const uint16_t* cand = tile_boxes_.data() + t * n_boxes;
      const int n_cand = tile_count_[t];
      const int u1 = std::min(width_, (tx + 1) * kTile), v1 = std::min(height_, (ty + 1) * kTile);
      for (int v = ty * kTile; v < v1; ++v) {
        for (int u = tx * kTile; u < u1; ++u) {
          const std::size_t i = index(u, v);
          if (!valid_[i]) continue;
          const Eigen::Vector3f d = R * bearing_[i];
          const Eigen::Vector3f inv(1.0f / d.x(), 1.0f / d.y(), 1.0f / d.z());
          // Exit of the room (seen from inside): the nearest of the three faces the ray points at.
          const float ex = (d.x() > 0.0f ? room_hi.x() : room_lo.x()) * inv.x();
          const float ey = (d.y() > 0.0f ? room_hi.y() : room_lo.y()) * inv.y();
          const float ez = (d.z() > 0.0f ? room_hi.z() : room_lo.z()) * inv.z();
          float t_hit = ex;
          int axis = 0;
          if (ey < t_hit) { t_hit = ey; axis = 1; }
          if (ez < t_hit) { t_hit = ez; axis = 2; }
          int face = 2 * axis + (d[axis] > 0.0f ? 1 : 0);
          const SceneBox* hit_box = &sc.room;
          for (int c = 0; c < n_cand; ++c) {
            const BoxRel& br = rel[cand[c]];
            const float t1x = br.lo.x() * inv.x(), t2x = br.hi.x() * inv.x();
            const float t1y = br.lo.y() * inv.y(), t2y = br.hi.y() * inv.y();
            const float t1z = br.lo.z() * inv.z(), t2z = br.hi.z() * inv.z();
            const float nx = std::min(t1x, t2x), ny = std::min(t1y, t2y), nz = std::min(t1z, t2z);
            const float fx = std::max(t1x, t2x), fy = std::max(t1y, t2y), fz = std::max(t1z, t2z);
            const float t_near = std::max(nx, std::max(ny, nz));
            const float t_far = std::min(fx, std::min(fy, fz));
            if (t_near <= t_far && t_near > 0.0f && t_near < t_hit) {
              t_hit = t_near;
              axis = (t_near == nx) ? 0 : ((t_near == ny) ? 1 : 2);
              face = 2 * axis + (d[axis] < 0.0f ? 1 : 0);  // entering through the max face when moving down the axis
              hit_box = &sc.boxes[cand[c]];
            }
          }
          float radiance;
          if (hit_box == &sc.room && face == 5 && !sc.has_ceiling) {
            radiance = sc.sky_radiance * (0.9f + 0.1f * d.z());
          } else {
            const Eigen::Vector3f p = t_hit * d;  // relative to the camera centre
            const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
            const auto f = static_cast<std::size_t>(face);
            float albedo;
            if (sc.flat_albedo) {
              albedo = sc.flat_albedo_value;
            } else {
              const float inv_texel = 1.0f / hit_box->texel_m;
              const float tu = (p[a1] + o[a1]) * inv_texel + hit_box->uv_offset[f].x();
              const float tv = (p[a2] + o[a2]) * inv_texel + hit_box->uv_offset[f].y();
              // Footprint in texels: distance x pixel angle, stretched by the incidence angle.
              const float footprint = t_hit * pixel_angle_rad_[i] * inv_texel / std::max(std::abs(d[axis]), 0.2f);
              albedo = sc.textures[hit_box->texture[f]].trilinear(tu, tv, fast_log2(std::max(footprint, 1e-6f)));
            }
            if (have_dots) {
              for (const SceneDot& dot : sc.dots) {
                const float r2 = (p + o - dot.centre_m).squaredNorm();
                albedo += dot.amplitude * std::exp(-r2 / (2.0f * dot.sigma_m * dot.sigma_m));
              }
            }
            radiance = albedo * hit_box->shade[f];
          }
          accum[i] += weight * radiance;
        }
      }
    }
  }
}

void CameraRenderer::develop(const std::vector<float>& radiance, double gain, uint64_t frame_seed, cv::Mat& out) const {
  if (radiance.size() != pixel_count()) throw std::invalid_argument("renderer: radiance buffer has the wrong size");
  out.create(height_, width_, CV_8UC1);
  const auto scale = static_cast<float>(gain * photometric_.dn_per_radiance);
  // xorshift32 needs a non-zero state.
  auto state = static_cast<uint32_t>(frame_seed ^ (frame_seed >> 32));
  if (state == 0) state = 0x9E3779B9u;
  const bool noise = photometric_.noise;
  for (int v = 0; v < height_; ++v) {
    uint8_t* row = out.ptr<uint8_t>(v);
    for (int u = 0; u < width_; ++u) {
      const std::size_t i = index(u, v);
      float dn = radiance[i] * scale * vignette_[i];
      if (noise) {
        state ^= state << 13;
        state ^= state >> 17;
        state ^= state << 5;
        const float mean = std::clamp(dn, 0.0f, 255.0f);
        dn += noise_sigma_[static_cast<std::size_t>(mean)] * gauss_table_[state >> 16];
      }
      row[u] = static_cast<uint8_t>(std::clamp(std::nearbyint(dn), 0.0f, 255.0f));
    }
  }
}

}  // namespace vio::tools
