#pragma once
// The 3D world the cameras see: the inside of an axis-aligned room (floor, walls, optional ceiling;
// without a ceiling the top is sky) plus solid axis-aligned boxes, all textured with procedural
// mip-mapped textures, plus optional Gaussian "dots" painted on surfaces (markers for tests).
// Axis-aligned geometry keeps the per-pixel ray cast to a few slab tests (Kay & Kajiya, SIGGRAPH
// 1986) and texture coordinates to two of the hit point's coordinates.
#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include <string>

#include "vio/tools/sim/procedural_texture.hpp"

namespace vio::tools {

// An axis-aligned box; faces 0..5 = -x, +x, -y, +y, -z, +z.
struct SceneBox {
  Eigen::Vector3f min_m = Eigen::Vector3f::Zero();
  Eigen::Vector3f max_m = Eigen::Vector3f::Ones();
  std::array<uint8_t, 6> texture{};          // index into Scene::textures per face
  std::array<Eigen::Vector2f, 6> uv_offset{};  // texel offset per face (decorrelates repeated textures)
  std::array<float, 6> shade{1, 1, 1, 1, 1, 1};  // per-face brightness (fixed directional light)
  float texel_m = 0.005f;                     // metres per level-0 texel
};

// A Gaussian dot added to the albedo: albedo += amplitude exp(-|x - centre|^2 / (2 sigma^2)).
struct SceneDot {
  Eigen::Vector3f centre_m = Eigen::Vector3f::Zero();
  float sigma_m = 0.01f;
  float amplitude = 1.0f;
};

struct Scene {
  SceneBox room;        // seen from inside
  bool has_ceiling = true;
  float sky_radiance = 0.9f;
  std::vector<SceneBox> boxes;  // seen from outside
  std::vector<MipTexture> textures;
  std::vector<SceneDot> dots;
  // If set, every surface has this albedo instead of its texture (tests: a flat background).
  bool flat_albedo = false;
  float flat_albedo_value = 0.1f;
};

// How the scene around a motion should look (filled in by a profile or by defaults for a file).
struct SceneBoxHint {
  Eigen::Vector3d min_m;
  Eigen::Vector3d max_m;
};
struct SceneLayout {
  bool indoor = true;                  // a ceiling closes the room
  double wall_margin_m = 2.0;          // outer walls: bounding box of the path + this
  double box_density_per_m2 = 0.05;    // random clutter boxes per m^2 of floor
  double box_clearance_m = 0.8;        // clutter keeps this far from the path
  std::vector<SceneBoxHint> structure; // fixed structure (e.g. the inner wall block of a corridor loop)
  // Real photographs used as the first textures (the rest stay procedural): any image OpenCV reads,
  // taken as grey, resized to the texture size and scaled to the procedural textures' range, so
  // corners and KLT see real image statistics. Throws std::runtime_error naming an unreadable file.
  std::vector<std::string> texture_images;
};

// Builds room + structure + random clutter around `path_m` (camera / body positions), with
// `texture_count` textures of 2^texture_log2 texels. Deterministic in `seed`.
Scene build_scene(const std::vector<Eigen::Vector3d>& path_m, const SceneLayout& layout, uint64_t seed,
                  int texture_count = 8, int texture_log2 = 9);

// Per-face shade of a face with outward normal index `face` (0..5) under the scene's fixed light.
float face_shade(int face);

}  // namespace vio::tools
