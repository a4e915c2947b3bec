#pragma once
// Portable random numbers for the simulator. std::mt19937_64's output sequence is fixed by the C++
// standard, but std::normal_distribution / std::uniform_real_distribution are implementation-defined,
// so the same seed would give different datasets on libstdc++ and libc++. Everything here derives
// from the raw 64-bit engine output with formulas written out, so same seed -> same bytes everywhere.
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>

namespace vio::tools {

class GaussianRng {
 public:
  explicit GaussianRng(uint64_t seed) : engine_(seed) {}

  // Uniform in [0, 1): the top 53 bits of one engine draw, scaled by 2^-53 (exact in double).
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // Uniform integer in [0, n), n > 0 (modulo bias is < n / 2^64, irrelevant here).
  uint64_t index(uint64_t n) { return engine_() % n; }
  uint64_t bits() { return engine_(); }

  // Standard normal by the Box-Muller transform (Box & Muller, Ann. Math. Statist. 29, 1958):
  // z0 = sqrt(-2 ln u1) cos(2 pi u2), z1 = sqrt(-2 ln u1) sin(2 pi u2); z1 is cached for the next call.
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double u1 = 1.0 - uniform();  // (0, 1]: log() stays finite
    const double u2 = uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    const double a = 2.0 * std::numbers::pi * u2;
    spare_ = r * std::sin(a);
    has_spare_ = true;
    return r * std::cos(a);
  }

 private:
  std::mt19937_64 engine_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

// Independent streams from one user seed (splitmix64 finaliser of seed + stream constant), so that
// e.g. enabling faults does not change the IMU noise sequence.
inline uint64_t derive_seed(uint64_t seed, uint64_t stream) {
  uint64_t z = seed + 0x9E3779B97F4A7C15ULL * (stream + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

}  // namespace vio::tools
