#pragma once
// Procedural grey-level textures with a mip-map chain, generated once per scene. The content is
// chosen so that feature detectors and trackers behave as on real indoor images: multi-octave value
// noise (Perlin, "An image synthesizer", SIGGRAPH 1985; value-noise variant) for low-contrast
// gradients, plus random rectangles, discs and lines that create sharp edges and Shi-Tomasi corners.
// All textures tile (period = size), so faces of any extent can be covered.
#include <cstdint>
#include <string>
#include <vector>

namespace vio::tools {

class MipTexture {
 public:
  // size = 2^size_log2 texels square; level 0 from `texels` (row-major, albedo in [0, 1]).
  MipTexture(int size_log2, std::vector<float> texels);

  int levels() const { return static_cast<int>(levels_.size()); }
  int size(int level) const { return size_ >> level; }
  // Bilinear sample at texel coordinates (u, v) of level 0 (wrapping), on `level`.
  float bilinear(float u, float v, int level) const;
  // Trilinear ("brilinear": the two levels are blended over the middle half of each level interval
  // only): `lod` = log2(texel footprint in level-0 texels), clamped to the chain.
  float trilinear(float u, float v, float lod) const;
  float texel(int level, int x, int y) const;

 private:
  int size_;
  std::vector<std::vector<float>> levels_;
};

// A texture of 2^size_log2 texels square; deterministic in `seed`.
MipTexture make_procedural_texture(int size_log2, uint64_t seed);

// A texture from an image file (grey, area-resampled to 2^size_log2 square, texels in [0.02, 0.98]).
// Throws std::runtime_error naming the file when it cannot be read or decoded.
MipTexture load_image_texture(const std::string& path, int size_log2);

}  // namespace vio::tools
