// The IMU noise generator against its continuous-time specification: white-noise std, bias random
// walk step and the Allan deviation at tau = 1 s (IEEE Std 952-1997, Annex C).
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "euroc_imu_noise.hpp"
#include "vio/tools/sim/imu_synthesis.hpp"

namespace vio::tools {
namespace {

constexpr double kRateHz = 200.0, kDt = 1.0 / kRateHz;

// Overlapping Allan variance of rate samples y at cluster time m dt.
double allan_variance(const std::vector<double>& y, std::size_t m) {
  std::vector<double> theta(y.size() + 1, 0.0);
  for (std::size_t k = 0; k < y.size(); ++k) theta[k + 1] = theta[k] + y[k] * kDt;
  const double tau = static_cast<double>(m) * kDt;
  double sum = 0.0;
  const std::size_t n = theta.size() - 2 * m;
  for (std::size_t k = 0; k < n; ++k) {
    const double d = theta[k + 2 * m] - 2.0 * theta[k + m] + theta[k];
    sum += d * d;
  }
  return sum / (2.0 * tau * tau * static_cast<double>(n));
}

struct Series {
  std::vector<double> gyro[3], accel[3];
  std::vector<double> gyro_bias_step[3], accel_bias_step[3];
};

Series generate(const core::ImuNoise& noise, std::size_t samples, uint64_t seed) {
  ImuNoiseGenerator gen(noise, seed);
  Series s;
  const ImuReading zero{};
  for (std::size_t k = 0; k < samples; ++k) {
    const Eigen::Vector3d bg = gen.gyro_bias(), ba = gen.accel_bias();
    const ImuReading r = gen.corrupt(zero);
    for (int a = 0; a < 3; ++a) {
      s.gyro[a].push_back(r.gyro_rps[a]);
      s.accel[a].push_back(r.accel_mps2[a]);
      s.gyro_bias_step[a].push_back(gen.gyro_bias()[a] - bg[a]);
      s.accel_bias_step[a].push_back(gen.accel_bias()[a] - ba[a]);
    }
  }
  return s;
}

double stddev(const std::vector<double>& v) {
  double mean = 0.0;
  for (double x : v) mean += x;
  mean /= static_cast<double>(v.size());
  double var = 0.0;
  for (double x : v) var += (x - mean) * (x - mean);
  return std::sqrt(var / static_cast<double>(v.size() - 1));
}

TEST(SimNoise, WhiteNoiseStdIsDensityOverSqrtDt) {
  core::ImuNoise n = test::euroc_imu_noise();
  n.gyro_random_walk = 0.0;
  n.accel_random_walk = 0.0;
  const Series s = generate(n, 200'000, 11);
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(stddev(s.gyro[a]) / (n.gyro_noise_density / std::sqrt(kDt)), 1.0, 0.01) << "gyro axis " << a;
    EXPECT_NEAR(stddev(s.accel[a]) / (n.accel_noise_density / std::sqrt(kDt)), 1.0, 0.01) << "accel axis " << a;
  }
}

TEST(SimNoise, BiasRandomWalkStepIsRandomWalkTimesSqrtDt) {
  const core::ImuNoise n = test::euroc_imu_noise();
  const Series s = generate(n, 200'000, 12);
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(stddev(s.gyro_bias_step[a]) / (n.gyro_random_walk * std::sqrt(kDt)), 1.0, 0.01);
    EXPECT_NEAR(stddev(s.accel_bias_step[a]) / (n.accel_random_walk * std::sqrt(kDt)), 1.0, 0.01);
  }
}

TEST(SimNoise, AllanDeviationAtOneSecondMatchesSpec) {
  const core::ImuNoise n = test::euroc_imu_noise();
  const std::size_t samples = static_cast<std::size_t>(3000.0 * kRateHz);  // 50 min of data
  const Series s = generate(n, samples, 13);
  const std::size_t m = static_cast<std::size_t>(kRateHz);  // tau = 1 s
  // sigma^2(tau) = N^2 / tau + K^2 tau / 3 at tau = 1 s.
  const double gyro_expected = std::sqrt(n.gyro_noise_density * n.gyro_noise_density + n.gyro_random_walk * n.gyro_random_walk / 3.0);
  const double accel_expected =
      std::sqrt(n.accel_noise_density * n.accel_noise_density + n.accel_random_walk * n.accel_random_walk / 3.0);
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(std::sqrt(allan_variance(s.gyro[a], m)) / gyro_expected, 1.0, 0.10) << "gyro axis " << a;
    EXPECT_NEAR(std::sqrt(allan_variance(s.accel[a], m)) / accel_expected, 1.0, 0.10) << "accel axis " << a;
  }
  // Wrong-model check: without the random-walk term the accel expectation is 25 % lower, outside 10 %.
  EXPECT_GT(accel_expected / n.accel_noise_density, 1.2);
}

TEST(SimNoise, SameSeedSameSequenceDifferentSeedDifferent) {
  const Series a = generate(test::euroc_imu_noise(), 1000, 5), b = generate(test::euroc_imu_noise(), 1000, 5), c = generate(test::euroc_imu_noise(), 1000, 6);
  EXPECT_EQ(a.gyro[0], b.gyro[0]);
  EXPECT_EQ(a.accel[2], b.accel[2]);
  EXPECT_NE(a.gyro[0], c.gyro[0]);
}

}  // namespace
}  // namespace vio::tools
