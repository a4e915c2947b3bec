#include "vio/tools/sim/procedural_texture.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "vio/tools/sim/gaussian_rng.hpp"

namespace vio::tools {

MipTexture::MipTexture(int size_log2, std::vector<float> texels) : size_(1 << size_log2) {
  if (size_log2 < 1 || size_log2 > 12 || texels.size() != static_cast<std::size_t>(size_) * static_cast<std::size_t>(size_)) {
    throw std::invalid_argument("MipTexture: texel count does not match 2^size_log2 squared");
  }
  levels_.push_back(std::move(texels));
  // Box-filtered 2x2 reduction down to 4x4 texels.
  for (int n = size_ / 2; n >= 4; n /= 2) {
    const std::vector<float>& src = levels_.back();
    const int m = 2 * n;
    std::vector<float> dst(static_cast<std::size_t>(n) * static_cast<std::size_t>(n));
    for (int y = 0; y < n; ++y) {
      for (int x = 0; x < n; ++x) {
        const auto i = static_cast<std::size_t>(2 * y * m + 2 * x);
        const auto m_sz = static_cast<std::size_t>(m);
        dst[static_cast<std::size_t>(y * n + x)] = 0.25f * (src[i] + src[i + 1] + src[i + m_sz] + src[i + m_sz + 1]);
      }
    }
    levels_.push_back(std::move(dst));
  }
}

float MipTexture::texel(int level, int x, int y) const {
  const int n = size_ >> level, mask = n - 1;
  return levels_[static_cast<std::size_t>(level)][static_cast<std::size_t>((y & mask) * n + (x & mask))];
}

float MipTexture::bilinear(float u, float v, int level) const {
  const float scale = 1.0f / static_cast<float>(1 << level);
  // Texel centres at integer + 0.5 (OpenGL convention), so level k's texel covers 2^k level-0 texels.
  const float x = u * scale - 0.5f, y = v * scale - 0.5f;
  const float fx0 = std::floor(x), fy0 = std::floor(y);
  const int x0 = static_cast<int>(fx0), y0 = static_cast<int>(fy0);
  const float ax = x - fx0, ay = y - fy0;
  const int n = size_ >> level, mask = n - 1;
  const float* L = levels_[static_cast<std::size_t>(level)].data();
  const int xa = x0 & mask, xb = (x0 + 1) & mask, ya = (y0 & mask) * n, yb = ((y0 + 1) & mask) * n;
  const float top = L[ya + xa] + ax * (L[ya + xb] - L[ya + xa]);
  const float bot = L[yb + xa] + ax * (L[yb + xb] - L[yb + xa]);
  return top + ay * (bot - top);
}

float MipTexture::trilinear(float u, float v, float lod) const {
  const float max_lod = static_cast<float>(levels() - 1);
  if (!(lod > 0.0f)) return bilinear(u, v, 0);
  if (lod >= max_lod) return bilinear(u, v, levels() - 1);
  const int l0 = static_cast<int>(lod);
  // "Brilinear": blend the two levels only in the middle half of the interval, use one level
  // elsewhere. Continuous in lod (no popping), half the texel fetches of full trilinear on average.
  const float f = std::clamp(2.0f * (lod - static_cast<float>(l0)) - 0.5f, 0.0f, 1.0f);
  if (f == 0.0f) return bilinear(u, v, l0);
  if (f == 1.0f) return bilinear(u, v, l0 + 1);
  const float a = bilinear(u, v, l0);
  return a + f * (bilinear(u, v, l0 + 1) - a);
}

namespace {

float smooth(float t) { return t * t * (3.0f - 2.0f * t); }

// Tileable value noise with `cells` lattice cells across the texture.
void add_value_noise(std::vector<float>& img, int n, int cells, float amplitude, GaussianRng& rng) {
  std::vector<float> lattice(static_cast<std::size_t>(cells * cells));
  for (float& v : lattice) v = static_cast<float>(rng.uniform(-1.0, 1.0));
  const float cell = static_cast<float>(n) / static_cast<float>(cells);
  for (int y = 0; y < n; ++y) {
    const float gy = static_cast<float>(y) / cell;
    const int y0 = static_cast<int>(gy);
    const float ty = smooth(gy - static_cast<float>(y0));
    for (int x = 0; x < n; ++x) {
      const float gx = static_cast<float>(x) / cell;
      const int x0 = static_cast<int>(gx);
      const float tx = smooth(gx - static_cast<float>(x0));
      auto at = [&](int i, int j) { return lattice[static_cast<std::size_t>((j % cells) * cells + (i % cells))]; };
      const float top = at(x0, y0) + tx * (at(x0 + 1, y0) - at(x0, y0));
      const float bot = at(x0, y0 + 1) + tx * (at(x0 + 1, y0 + 1) - at(x0, y0 + 1));
      img[static_cast<std::size_t>(y * n + x)] += amplitude * (top + ty * (bot - top));
    }
  }
}

}  // namespace

MipTexture make_procedural_texture(int size_log2, uint64_t seed) {
  const int n = 1 << size_log2;
  GaussianRng rng(seed);
  std::vector<float> img(static_cast<std::size_t>(n) * static_cast<std::size_t>(n), static_cast<float>(rng.uniform(0.35, 0.6)));
  // Octaves 4..64 cells, amplitude halving per octave (fractional Brownian motion).
  float amp = 0.22f;
  for (int cells = 4; cells <= 64 && cells <= n / 2; cells *= 2, amp *= 0.5f) add_value_noise(img, n, cells, amp, rng);
  auto wrap = [n](int v) { return ((v % n) + n) % n; };
  auto paint = [&](int x, int y, float value, float alpha) {
    float& p = img[static_cast<std::size_t>(wrap(y) * n + wrap(x))];
    p += alpha * (value - p);
  };
  const double nd = static_cast<double>(n);
  // Rectangles (posters, panels, tiles): hard edges, four corners each.
  const int rects = 28;
  for (int k = 0; k < rects; ++k) {
    const int x0 = static_cast<int>(rng.index(static_cast<uint64_t>(n))), y0 = static_cast<int>(rng.index(static_cast<uint64_t>(n)));
    const int w = static_cast<int>(rng.uniform(0.02, 0.16) * nd), h = static_cast<int>(rng.uniform(0.02, 0.16) * nd);
    const auto value = static_cast<float>(rng.uniform() < 0.5 ? rng.uniform(0.02, 0.25) : rng.uniform(0.7, 0.98));
    const auto alpha = static_cast<float>(rng.uniform(0.6, 1.0));
    for (int y = y0; y < y0 + h; ++y)
      for (int x = x0; x < x0 + w; ++x) paint(x, y, value, alpha);
  }
  // Discs (blobs) with a one-texel soft rim.
  const int discs = 24;
  for (int k = 0; k < discs; ++k) {
    const double cx = rng.uniform(0.0, nd), cy = rng.uniform(0.0, nd), r = rng.uniform(0.01, 0.05) * nd;
    const auto value = static_cast<float>(rng.uniform() < 0.5 ? rng.uniform(0.0, 0.2) : rng.uniform(0.75, 1.0));
    for (int y = static_cast<int>(cy - r - 1); y <= static_cast<int>(cy + r + 1); ++y) {
      for (int x = static_cast<int>(cx - r - 1); x <= static_cast<int>(cx + r + 1); ++x) {
        const double d = std::hypot(x + 0.5 - cx, y + 0.5 - cy);
        const double a = std::clamp(r + 0.5 - d, 0.0, 1.0);
        if (a > 0.0) paint(x, y, value, static_cast<float>(a));
      }
    }
  }
  // Lines (cables, seams, tile grout).
  const int lines = 12;
  for (int k = 0; k < lines; ++k) {
    const double x0 = rng.uniform(0.0, nd), y0 = rng.uniform(0.0, nd), ang = rng.uniform(0.0, 6.283185307179586);
    const double len = rng.uniform(0.1, 0.5) * nd, width = rng.uniform(1.0, 3.0);
    const auto value = static_cast<float>(rng.uniform() < 0.5 ? 0.08 : 0.92);
    for (double s = 0.0; s < len; s += 0.5) {
      for (double w = -width / 2.0; w <= width / 2.0; w += 0.5) {
        paint(static_cast<int>(x0 + s * std::cos(ang) - w * std::sin(ang)),
              static_cast<int>(y0 + s * std::sin(ang) + w * std::cos(ang)), value, 0.9f);
      }
    }
  }
  for (float& p : img) p = std::clamp(p, 0.02f, 0.98f);
  return MipTexture(size_log2, std::move(img));
}

MipTexture load_image_texture(const std::string& path, int size_log2) {
  const cv::Mat img = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (img.empty()) throw std::runtime_error("texture image '" + path + "': cannot be read or decoded");
  const int n = 1 << size_log2;
  cv::Mat resized;
  cv::resize(img, resized, cv::Size(n, n), 0.0, 0.0, cv::INTER_AREA);
  std::vector<float> texels(static_cast<std::size_t>(n) * static_cast<std::size_t>(n));
  for (int y = 0; y < n; ++y) {
    const auto* row = resized.ptr<std::uint8_t>(y);
    for (int x = 0; x < n; ++x) {
      // Same range as the procedural textures: never pure black or white, so lighting stays visible.
      texels[static_cast<std::size_t>(y * n + x)] = 0.02f + 0.96f * static_cast<float>(row[x]) / 255.0f;
    }
  }
  return MipTexture(size_log2, std::move(texels));
}

}  // namespace vio::tools
