// PosePublisher: one CAN epoch per IMU sample, invalid pose until the estimator has a state, then
// the propagated state (a level device at rest stays put), a new state taken over from the channel,
// failed sends counted (a full bus never blocks), and on_imu allocates nothing.
#include "vio/firmware/pose_publisher.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "euroc_imu_noise.hpp"
#include "vio/drivers/fake_can_bus.hpp"
#include "vio/drivers/fake_clock.hpp"
#include "vio/rt/alloc_guard.hpp"

namespace vio::firmware {
namespace {

hal::ImuSample at_rest(std::int64_t t_ns, std::uint64_t seq) {
  hal::ImuSample s;
  s.t_ns = t_ns;
  s.seq = seq;
  s.accel_mps2 = {0.0, 0.0, 9.81};  // level, at rest: specific force +g along +z
  return s;
}

StateSnapshot level_state(std::int64_t t_ns, std::array<double, 3> p, std::uint8_t reset_counter) {
  StateSnapshot s;
  s.t_ns = t_ns;
  s.p_w_m = p;
  s.status = EstimatorStatus::inertial_only;
  s.reset_counter = reset_counter;
  for (std::size_t k = 0; k < 15; ++k) s.covariance[k * 15 + k] = 1e-4;
  return s;
}

constexpr std::int64_t kDt = 5'000'000;  // 200 Hz

TEST(PosePublisher, EpochPerSampleAndStateTakeOver) {
  ASSERT_TRUE(rt::alloc_guard::replacement_active());
  drivers::FakeClock clock;
  drivers::FakeCanBus bus(clock, 4096);
  rt::LatestValue<StateSnapshot> channel;
  PosePublisher pub(channel, test::euroc_imu_noise(), &bus, PoseCanConfig{});

  for (std::uint64_t k = 0; k < 10; ++k) pub.on_imu(at_rest(static_cast<std::int64_t>(k) * kDt, k), 0);
  auto st = pub.stats();
  EXPECT_EQ(st.epochs, 10U);
  EXPECT_EQ(st.poses, 0U) << "no estimator state yet: epochs go out, poses do not";
  EXPECT_EQ(st.epochs_by_status[0], 10U);
  PublishedPose p;
  EXPECT_FALSE(pub.pop_pose(p));

  channel.publish(level_state(9 * kDt, {1.0, 2.0, 3.0}, 0));
  {
    rt::AllocGuard guard;
    for (std::uint64_t k = 10; k < 210; ++k) pub.on_imu(at_rest(static_cast<std::int64_t>(k) * kDt, k), 0);
    EXPECT_EQ(guard.allocations(), 0U) << "on_imu allocated on the publisher thread";
  }
  st = pub.stats();
  EXPECT_EQ(st.epochs, 210U);
  EXPECT_EQ(st.poses, 200U);
  EXPECT_EQ(st.epochs_by_status[static_cast<std::size_t>(EstimatorStatus::inertial_only)], 200U);
  EXPECT_EQ(st.can_frames_failed, 0U);
  // Default rates: 5 pose-group frames every epoch, velocity and rate every 4th epoch.
  EXPECT_GE(st.can_frames_out, 210U * 5U);
  std::size_t n = 0;
  while (pub.pop_pose(p)) {
    ++n;
    // At rest and level with exact gravity, the propagated position stays at the state's.
    EXPECT_NEAR(p.p_w_m[0], 1.0, 1e-9);
    EXPECT_NEAR(p.p_w_m[2], 3.0, 1e-6);
  }
  EXPECT_EQ(n, 200U);

  // A newer state (a re-initialisation) is taken over at once and counted as a reset.
  channel.publish(level_state(209 * kDt, {-5.0, 0.0, 0.0}, 1));
  pub.on_imu(at_rest(210 * kDt, 210), 0);
  ASSERT_TRUE(pub.pop_pose(p));
  EXPECT_NEAR(p.p_w_m[0], -5.0, 1e-9);
  EXPECT_EQ(pub.stats().state_resets, 1U);
}

// A state stamped after the sample being published (the estimator dead-reckons at IMU times and can
// run ahead of the publisher in a lossless replay) waits until the samples reach it; its status
// counts at once.
TEST(PosePublisher, StateAheadOfTheSampleWaitsForItsTime) {
  rt::LatestValue<StateSnapshot> channel;
  PosePublisher pub(channel, test::euroc_imu_noise(), nullptr, PoseCanConfig{});
  StateSnapshot first = level_state(0, {1.0, 0.0, 0.0}, 0);
  first.status = EstimatorStatus::tracking;
  channel.publish(first);
  for (std::uint64_t k = 0; k < 10; ++k) pub.on_imu(at_rest(static_cast<std::int64_t>(k) * kDt, k), 0);
  PublishedPose p;
  while (pub.pop_pose(p)) EXPECT_EQ(p.status, EstimatorStatus::tracking);

  channel.publish(level_state(20 * kDt, {7.0, 0.0, 0.0}, 0));  // inertial_only, 10 samples ahead
  for (std::uint64_t k = 10; k < 20; ++k) {
    pub.on_imu(at_rest(static_cast<std::int64_t>(k) * kDt, k), 0);
    ASSERT_TRUE(pub.pop_pose(p));
    EXPECT_NEAR(p.p_w_m[0], 1.0, 1e-9) << "a state from the future taken over at sample " << k;
    EXPECT_EQ(p.status, EstimatorStatus::inertial_only) << "the newest status is not sent at once";
  }
  pub.on_imu(at_rest(20 * kDt, 20), 0);
  ASSERT_TRUE(pub.pop_pose(p));
  EXPECT_NEAR(p.p_w_m[0], 7.0, 1e-9) << "not taken over when the samples reached it";
}

// Samples at full scale are not propagated: the pose holds over them, and tracking is not claimed.
TEST(PosePublisher, SaturatedSamplesHoldThePoseAndAreNotTracking) {
  rt::LatestValue<StateSnapshot> channel;
  PosePublisher pub(channel, test::euroc_imu_noise(), nullptr, PoseCanConfig{}, false, core::ImuRange{34.9, 156.9});
  StateSnapshot s = level_state(0, {0.0, 0.0, 0.0}, 0);
  s.status = EstimatorStatus::tracking;
  channel.publish(s);
  pub.on_imu(at_rest(0, 0), 0);
  for (std::uint64_t k = 1; k <= 20; ++k) {
    hal::ImuSample shock = at_rest(static_cast<std::int64_t>(k) * kDt, k);
    shock.accel_mps2 = {156.9, -156.9, 156.9};  // clipped at +-16 g
    pub.on_imu(shock, 0);
  }
  pub.on_imu(at_rest(21 * kDt, 21), 0);
  PublishedPose p;
  std::size_t n = 0, tracking = 0;
  while (pub.pop_pose(p)) {
    ++n;
    if (p.status == EstimatorStatus::tracking) ++tracking;
    // 100 ms of +-16 g integrated would move it metres; left out, it stays within the rest state.
    EXPECT_LT(std::abs(p.p_w_m[0]) + std::abs(p.p_w_m[1]) + std::abs(p.p_w_m[2]), 1e-6) << "at pose " << n;
  }
  EXPECT_EQ(n, 22U);
  EXPECT_EQ(tracking, 2U) << "only the two real samples may say tracking";
}

TEST(PosePublisher, FullBusIsCountedNeverWaitedFor) {
  drivers::FakeClock clock;
  drivers::FakeCanBus bus(clock, 4096);
  bus.set_tx_queue_full(true);
  rt::LatestValue<StateSnapshot> channel;
  PosePublisher pub(channel, test::euroc_imu_noise(), &bus, PoseCanConfig{});
  for (std::uint64_t k = 0; k < 8; ++k) pub.on_imu(at_rest(static_cast<std::int64_t>(k) * kDt, k), 0);
  const auto st = pub.stats();
  EXPECT_EQ(st.epochs, 8U);
  EXPECT_EQ(st.can_frames_out, 0U);
  EXPECT_GE(st.can_frames_failed, 8U * 5U);
}

}  // namespace
}  // namespace vio::firmware
