// Real-time contract of vio_core_imu: adding samples (and reset, predict, residual with Jacobians)
// allocates nothing. Links the operator new replacement of vio::rt_alloc_guard, so it is its own
// executable.
#include <gtest/gtest.h>

#include "vio/core/imu/imu_preintegrator.hpp"
#include "vio/core/imu/imu_propagator.hpp"
#include "vio/core/imu/static_initializer.hpp"
#include "vio/rt/alloc_guard.hpp"

namespace vio::core {
namespace {

ImuNoise test_noise() {
  ImuNoise n;
  n.gyro_noise_density = 1.7e-4;
  n.gyro_random_walk = 2e-5;
  n.accel_noise_density = 2e-3;
  n.accel_random_walk = 3e-3;
  n.rate_hz = 200.0;
  return n;
}

ImuMeasurement sample(int64_t t_ns) {
  const double t = static_cast<double>(t_ns) * 1e-9;
  return {t_ns, Eigen::Vector3d(0.3 * std::sin(t), 0.2, -0.1 * t),
          Eigen::Vector3d(0.5, 0.1 * std::cos(3.0 * t), 9.8)};
}

TEST(ImuAlloc, ReplacementIsActive) { EXPECT_TRUE(rt::alloc_guard::replacement_active()); }

TEST(ImuAlloc, PreintegratorAddResetResidualAllocateNothing) {
  ImuPreintegrator pre(test_noise());
  NavState xi;
  ImuResidualJacobians J;
  double sink = 0.0;
  rt::AllocGuard g;
  for (int interval = 0; interval < 20; ++interval) {
    const int64_t t0 = interval * 100'000'000LL + 1'234;
    pre.reset(t0, t0 + 100'000'000, ImuBias{});
    for (int64_t t = (t0 / 5'000'000) * 5'000'000; !pre.complete(); t += 5'000'000) {
      pre.add(sample(t));
    }
    const NavState xj = pre.predict(xi);
    sink += pre.residual(xi, xj, ImuBias{}, &J).norm() + J.d_bias.norm();
  }
  EXPECT_EQ(g.allocations(), 0U);
  EXPECT_TRUE(std::isfinite(sink));
}

TEST(ImuAlloc, PropagatorAddAllocatesNothing) {
  ImuPropagator prop(test_noise());
  prop.reset(NavState{}, ImuBias{}, Matrix15d::Identity() * 1e-4);
  rt::AllocGuard g;
  for (int64_t t = 0; t < 2'000'000'000; t += 5'000'000) {
    prop.add(sample(t));
  }
  EXPECT_EQ(g.allocations(), 0U);
  EXPECT_GT(prop.propagated_ns(), 0);
}

TEST(ImuAlloc, StaticInitializerAddAllocatesNothing) {
  StaticInitializer init(StaticInitializerConfig{}, test_noise());  // allocates its window here
  rt::AllocGuard g;
  for (int64_t t = 0; t < 2'000'000'000; t += 5'000'000) {
    init.add({t, Eigen::Vector3d(0.01, 0.0, 0.0), Eigen::Vector3d(0.0, 0.0, 9.81)});
  }
  EXPECT_EQ(g.allocations(), 0U);
  EXPECT_TRUE(init.initialized());
}

}  // namespace
}  // namespace vio::core
