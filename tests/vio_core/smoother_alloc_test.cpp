// The smoother's steady state allocates nothing: every IMU sample and frame update (solve,
// marginalisation, frame drop, re-anchoring, covariance) after the window has filled, counted by the
// operator new hook of rt::alloc_guard.
#include <gtest/gtest.h>

#include <vector>

#include "estimator_scenario.hpp"
#include "vio/core/estimator/sliding_window_smoother.hpp"
#include "vio/rt/alloc_guard.hpp"

namespace vio::core {
namespace {

TEST(SmootherAlloc, ReplacementIsActive) { EXPECT_TRUE(rt::alloc_guard::replacement_active()); }

// wheeled: the ground-vehicle scenario with the non-holonomic and wheel-speed factors (wheel speeds
// at 50 Hz fed in the guarded section too).
void run_allocation_free(bool stereo, bool estimate_time_offset = false, bool wheeled = false,
                         bool estimate_extrinsics = false) {
  test::ScenarioOptions o;
  o.stereo = stereo;
  o.ground_vehicle = wheeled;
  test::Scenario sc(o);
  SmootherConfig cfg;
  cfg.time_budget_ms = 1e9;  // deterministic iterations whatever the build's speed
  cfg.estimate_time_offset = estimate_time_offset;
  cfg.estimate_extrinsics = estimate_extrinsics;
  cfg.non_holonomic.enabled = wheeled;
  cfg.non_holonomic.forward_i = Eigen::Vector3d::UnitX();
  cfg.non_holonomic.up_i = Eigen::Vector3d::UnitZ();
  cfg.non_holonomic.p_i_v_m = o.ground.p_i_v_m;
  cfg.wheel_speed.enabled = wheeled;
  SlidingWindowSmoother sm(cfg, sc.noise(), sc.cam0(), stereo ? &sc.cam1() : nullptr);
  const int64_t t0 = 1'000'000'000, dt_imu = 5'000'000, dt_cam = 50'000'000;
  const int64_t t_end = t0 + 8'000'000'000, t_guard = t0 + 3'000'000'000;
  // Inputs are made before the guarded section (the scenario itself allocates).
  std::vector<ImuMeasurement> imu;
  std::vector<TrackedFrame> frames;
  std::vector<WheelSpeedMeasurement> wheel;
  for (int64_t t = t0 - 100'000'000; t <= t_end; t += dt_imu) {
    imu.push_back(sc.imu(t));
    if (wheeled && t % 20'000'000 == 0) wheel.push_back({t, sc.ground().speed(static_cast<double>(t) * 1e-9)});
    if (t > t0 && (t - t0) % dt_cam == 0) frames.push_back(sc.frame(t));
  }
  std::size_t next_frame = 0, next_wheel = 0;
  std::size_t guarded_allocations = 0, guarded_updates = 0, marginalised = 0, dropped = 0;
  for (const ImuMeasurement& m : imu) {
    const bool guarded = m.t_ns >= t_guard;
    rt::AllocGuard g;
    sm.add_imu(m);
    if (next_wheel < wheel.size() && wheel[next_wheel].t_ns == m.t_ns) {
      EXPECT_TRUE(sm.add_wheel_speed(wheel[next_wheel++]));
    }
    if (m.t_ns == t0) sm.initialize(sc.truth(t0), test::scenario_initial_covariance());
    // Each frame a camera period late, so the IMU covers it whatever the estimated offset.
    if (next_frame < frames.size() && frames[next_frame].t_ns + dt_cam == m.t_ns) {
      const SmootherUpdate u = sm.add_frame(frames[next_frame++]);
      EXPECT_EQ(u.rejection, FrameRejection::kNone);
      if (wheeled && guarded) {  // every state covered: the factor really is in these updates
        EXPECT_EQ(u.wheel_speed_states, sm.frames() + (u.marginalized_oldest || u.dropped_frame ? 1 : 0));
      }
      if (guarded) {
        ++guarded_updates;
        marginalised += u.marginalized_oldest ? 1 : 0;
        dropped += u.dropped_frame ? 1 : 0;
      }
    }
    (void)sm.gyro_rotation(m.t_ns - dt_cam, m.t_ns);
    if (guarded) guarded_allocations += g.allocations();
  }
  EXPECT_EQ(guarded_allocations, 0U);
  EXPECT_GT(guarded_updates, 90U);
  EXPECT_GT(marginalised, 10U);  // both window strategies ran inside the guarded part
  EXPECT_GT(dropped, 10U);
  EXPECT_LT((sm.newest().nav.p_w - sc.truth(sm.newest().nav.t_ns).nav.p_w).norm(), 0.3);
}

TEST(SmootherAlloc, MonocularSteadyStateAllocatesNothing) { run_allocation_free(false); }
TEST(SmootherAlloc, StereoSteadyStateAllocatesNothing) { run_allocation_free(true); }
TEST(SmootherAlloc, WheelSpeedAndNonHolonomicAllocateNothing) { run_allocation_free(false, false, true); }
// The online time offset alone (mono), and with the extrinsic (stereo: all seven globals).
TEST(SmootherAlloc, OnlineCalibrationAllocatesNothing) {
  run_allocation_free(false, true);
  run_allocation_free(true, true, false, true);
}

}  // namespace
}  // namespace vio::core
