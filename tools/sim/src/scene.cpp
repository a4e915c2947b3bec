#include "vio/tools/sim/scene.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "vio/tools/sim/gaussian_rng.hpp"

namespace vio::tools {

float face_shade(int face) {
  // Lambert with ambient: 0.6 + 0.4 max(0, n . l), light from above and one side. The normal of
  // face f is -e_(f/2) for even f and +e_(f/2) for odd f.
  static const Eigen::Vector3f light = Eigen::Vector3f(0.35f, 0.55f, 0.76f).normalized();
  const int axis = face / 2;
  const float sign = (face % 2 == 0) ? -1.0f : 1.0f;
  return 0.6f + 0.4f * std::max(0.0f, sign * light[axis]);
}

namespace {

void texture_box(SceneBox& b, GaussianRng& rng, int texture_count, bool inward, double texel_m) {
  for (int f = 0; f < 6; ++f) {
    b.texture[static_cast<std::size_t>(f)] = static_cast<uint8_t>(rng.index(static_cast<uint64_t>(texture_count)));
    b.uv_offset[static_cast<std::size_t>(f)] =
        Eigen::Vector2f(static_cast<float>(rng.uniform(0.0, 4096.0)), static_cast<float>(rng.uniform(0.0, 4096.0)));
    // A room's faces are seen from inside: its floor (face 4, -z) has normal +z.
    const int lit = inward ? (f ^ 1) : f;
    b.shade[static_cast<std::size_t>(f)] = face_shade(lit) * static_cast<float>(rng.uniform(0.85, 1.0));
  }
  b.texel_m = static_cast<float>(texel_m);
}

}  // namespace

Scene build_scene(const std::vector<Eigen::Vector3d>& path_m, const SceneLayout& layout, uint64_t seed, int texture_count,
                  int texture_log2) {
  Scene s;
  GaussianRng rng(seed);
  for (int k = 0; k < texture_count; ++k) {
    if (static_cast<std::size_t>(k) < layout.texture_images.size()) {
      s.textures.push_back(load_image_texture(layout.texture_images[static_cast<std::size_t>(k)], texture_log2));
    } else {
      s.textures.push_back(make_procedural_texture(texture_log2, derive_seed(seed, 100 + static_cast<uint64_t>(k))));
    }
  }
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (const Eigen::Vector3d& p : path_m) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  if (path_m.empty()) {
    lo.setZero();
    hi.setZero();
  }
  const double floor_z = std::min(0.0, lo.z() - 0.3);
  const double top_z = layout.indoor ? std::max(hi.z() + 1.2, floor_z + 2.6) : hi.z() + 8.0;
  s.room.min_m = Eigen::Vector3f(static_cast<float>(lo.x() - layout.wall_margin_m), static_cast<float>(lo.y() - layout.wall_margin_m),
                                 static_cast<float>(floor_z));
  s.room.max_m = Eigen::Vector3f(static_cast<float>(hi.x() + layout.wall_margin_m), static_cast<float>(hi.y() + layout.wall_margin_m),
                                 static_cast<float>(top_z));
  s.has_ceiling = layout.indoor;
  texture_box(s.room, rng, texture_count, true, 0.006);
  for (const SceneBoxHint& h : layout.structure) {
    SceneBox b;
    b.min_m = h.min_m.cast<float>();
    b.max_m = h.max_m.cast<float>();
    texture_box(b, rng, texture_count, false, 0.005);
    s.boxes.push_back(b);
  }
  // Clutter: boxes standing on the floor, rejected when they come within the clearance of the path.
  std::vector<Eigen::Vector3d> probe;
  for (std::size_t k = 0; k < path_m.size(); k += std::max<std::size_t>(1, path_m.size() / 4000)) probe.push_back(path_m[k]);
  const Eigen::Vector3d room_lo = s.room.min_m.cast<double>(), room_hi = s.room.max_m.cast<double>();
  const double area = (room_hi.x() - room_lo.x()) * (room_hi.y() - room_lo.y());
  const auto target = static_cast<int>(std::min(80.0, layout.box_density_per_m2 * area));
  int placed = 0;
  for (int attempt = 0; attempt < 40 * target && placed < target; ++attempt) {
    const double w = rng.uniform(0.4, 1.6), d = rng.uniform(0.4, 1.6);
    const double h = rng.uniform(0.5, layout.indoor ? std::min(2.4, top_z - floor_z - 0.2) : 4.0);
    const double x = rng.uniform(room_lo.x(), room_hi.x() - w);
    const double y = rng.uniform(room_lo.y(), room_hi.y() - d);
    const Eigen::Vector3d bmin(x, y, floor_z), bmax(x + w, y + d, floor_z + h);
    bool clear = true;
    for (const Eigen::Vector3d& p : probe) {
      const Eigen::Vector3d gap = (bmin - p).cwiseMax(p - bmax).cwiseMax(0.0);
      if (gap.norm() < layout.box_clearance_m) {
        clear = false;
        break;
      }
    }
    if (!clear) continue;
    SceneBox b;
    b.min_m = bmin.cast<float>();
    b.max_m = bmax.cast<float>();
    texture_box(b, rng, texture_count, false, rng.uniform(0.003, 0.006));
    s.boxes.push_back(b);
    ++placed;
  }
  return s;
}

}  // namespace vio::tools
