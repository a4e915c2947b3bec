#include "vio/core/frontend/illumination_normalizer.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

namespace vio::core {

namespace {
constexpr int kBins = 256;
// Reflect-101 index (what cv::copyMakeBorder(BORDER_REFLECT_101) pads with): n-1+k -> n-1-k.
int reflect101(int i, int n) { return i < n ? i : std::max(2 * (n - 1) - i, 0); }
}  // namespace

IlluminationNormalizer::IlluminationNormalizer(const IlluminationConfig& config) : config_(config) {
  if (config_.mode == IlluminationNormalization::kClahe) {
    if (!(config_.clahe_clip_limit > 0.0) || config_.clahe_tiles < 1) {
      throw std::invalid_argument("front end illumination: clahe_clip_limit must be > 0 and clahe_tiles >= 1");
    }
    lut_.resize(static_cast<std::size_t>(config_.clahe_tiles * config_.clahe_tiles * kBins));
  }
}

void IlluminationNormalizer::prepare(int width, int height) {
  if (width == width_ && height == height_) return;
  width_ = width;
  height_ = height;
  const int t = config_.clahe_tiles;
  // As cv::CLAHE: an image not divisible into the tiles is padded (reflect-101) by t - size % t on
  // both axes (so by a whole t on an axis that was divisible), and the tiles are of the padded image.
  const bool pad = width % t != 0 || height % t != 0;
  const int padded_w = pad ? width + t - width % t : width;
  const int padded_h = pad ? height + t - height % t : height;
  tile_w_ = padded_w / t;
  tile_h_ = padded_h / t;
  // Bilinear interpolation between the LUTs of the two nearest tile centres, per column (x) and
  // per row (y), in cv::CLAHE's float arithmetic: f = x * (1 / tile) - 0.5, weight f - floor(f).
  const auto axis = [t](int n, int tile, std::vector<int>& i1, std::vector<int>& i2, std::vector<float>& w) {
    i1.resize(static_cast<std::size_t>(n));
    i2.resize(static_cast<std::size_t>(n));
    w.resize(static_cast<std::size_t>(n));
    const float inv = 1.0F / static_cast<float>(tile);
    for (int x = 0; x < n; ++x) {
      const float f = static_cast<float>(x) * inv - 0.5F;
      const int a = cvFloor(f);
      w[static_cast<std::size_t>(x)] = f - static_cast<float>(a);
      i1[static_cast<std::size_t>(x)] = std::max(a, 0);
      i2[static_cast<std::size_t>(x)] = std::min(a + 1, t - 1);
    }
  };
  axis(width, tile_w_, col_tile1_, col_tile2_, col_w_);
  axis(height, tile_h_, row_tile1_, row_tile2_, row_w_);
  // Column tables as LUT offsets (tile index * 256).
  for (std::size_t x = 0; x < col_tile1_.size(); ++x) {
    col_tile1_[x] *= kBins;
    col_tile2_[x] *= kBins;
  }
}

// Contrast-limited adaptive histogram equalisation as cv::CLAHE computes it for 8-bit images
// (OpenCV imgproc/src/clahe.cpp: per-tile histogram, clip at max(int(clip * tile_area / 256), 1),
// clipped counts redistributed evenly with the remainder spread at a stride, cumulative LUT rounded
// from sum * 255 / tile_area, bilinear blend of the four nearest tiles' LUTs), reimplemented with
// preallocated buffers (no allocation per frame, no thread pool) and the same float blend, so the
// output is OpenCV's bit for bit (tests/vio_core/frontend_euroc_test checks it). An earlier Q8
// fixed-point blend, 1 DN off on 3.5 % of the pixels, shortened the mean track length on the moving
// benchmark by 1.5 % for a 10 % gain: not worth it.
void IlluminationNormalizer::clahe(const cv::Mat& src, cv::Mat& dst) {
  prepare(src.cols, src.rows);
  dst.create(src.rows, src.cols, CV_8UC1);
  const int t = config_.clahe_tiles;
  const int area = tile_w_ * tile_h_;
  const int clip = std::max(static_cast<int>(config_.clahe_clip_limit * area / kBins), 1);
  const float lut_scale = static_cast<float>(kBins - 1) / static_cast<float>(area);
  for (int ty = 0; ty < t; ++ty) {
    for (int tx = 0; tx < t; ++tx) {
      // Four sub-histograms break the store-to-load dependency of runs of equal pixels.
      std::array<std::array<int, kBins>, 4> h{};
      const int xa = tx * tile_w_, xb = xa + tile_w_;
      const bool pad_x = xb > src.cols;
      for (int y = ty * tile_h_; y < (ty + 1) * tile_h_; ++y) {
        const uint8_t* row = src.ptr<uint8_t>(reflect101(y, src.rows));
        if (!pad_x) {
          int x = xa;
          for (; x + 4 <= xb; x += 4) {
            ++h[0][row[x]];
            ++h[1][row[x + 1]];
            ++h[2][row[x + 2]];
            ++h[3][row[x + 3]];
          }
          for (; x < xb; ++x) ++h[0][row[x]];
        } else {
          for (int x = xa; x < xb; ++x) ++h[0][row[reflect101(x, src.cols)]];
        }
      }
      std::array<int, kBins> hist{};
      int clipped = 0;
      for (int i = 0; i < kBins; ++i) {
        const auto ui = static_cast<std::size_t>(i);
        hist[ui] = h[0][ui] + h[1][ui] + h[2][ui] + h[3][ui];
        if (hist[ui] > clip) {
          clipped += hist[ui] - clip;
          hist[ui] = clip;
        }
      }
      const int batch = clipped / kBins;
      int residual = clipped - batch * kBins;
      for (int& v : hist) v += batch;
      if (residual != 0) {
        const int step = std::max(kBins / residual, 1);
        for (int i = 0; i < kBins && residual > 0; i += step, --residual) ++hist[static_cast<std::size_t>(i)];
      }
      uint8_t* lut = &lut_[static_cast<std::size_t>((ty * t + tx) * kBins)];
      int sum = 0;
      for (int i = 0; i < kBins; ++i) {
        sum += hist[static_cast<std::size_t>(i)];
        lut[i] = cv::saturate_cast<uint8_t>(static_cast<float>(sum) * lut_scale);
      }
    }
  }
  const int* c1 = col_tile1_.data();
  const int* c2 = col_tile2_.data();
  const float* cw = col_w_.data();
  for (int y = 0; y < src.rows; ++y) {
    const auto uy = static_cast<std::size_t>(y);
    const uint8_t* p1 = &lut_[static_cast<std::size_t>(row_tile1_[uy] * t * kBins)];
    const uint8_t* p2 = &lut_[static_cast<std::size_t>(row_tile2_[uy] * t * kBins)];
    const float ya = row_w_[uy], ya1 = 1.0F - ya;
    const uint8_t* s = src.ptr<uint8_t>(y);
    uint8_t* d = dst.ptr<uint8_t>(y);
    for (int x = 0; x < src.cols; ++x) {
      const auto ux = static_cast<std::size_t>(x);
      const int v = s[x];
      const float xa = cw[ux], xa1 = 1.0F - xa;
      const float res = (static_cast<float>(p1[c1[ux] + v]) * xa1 + static_cast<float>(p1[c2[ux] + v]) * xa) * ya1 +
                        (static_cast<float>(p2[c1[ux] + v]) * xa1 + static_cast<float>(p2[c2[ux] + v]) * xa) * ya;
      d[x] = cv::saturate_cast<uint8_t>(res);
    }
  }
}

const cv::Mat& IlluminationNormalizer::apply(const cv::Mat& src, cv::Mat& dst) {
  switch (config_.mode) {
    case IlluminationNormalization::kNone:
      return src;
    case IlluminationNormalization::kClahe:
      clahe(src, dst);
      return dst;
    case IlluminationNormalization::kHistogramEqualize:
      cv::equalizeHist(src, dst);
      return dst;
  }
  return src;
}

}  // namespace vio::core
