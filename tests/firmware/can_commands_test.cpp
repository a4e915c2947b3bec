// Inbound CAN (issue 5): VIO_Command handled by PosePublisher between epochs and answered with a
// VIO_CommandAck (set origin: the pose math, composition, rejection without a valid pose, the
// ResetCounter rule; reset forwarded; unknown and malformed commands), the receive thread
// (InboundCanReceiver) on a fake bus (dispatch, commands / wheel speed disabled, wheel speed counter
// gaps, no allocation in its loop, concurrency with a publisher thread), the candump log reader of
// --can-in, and the replay input that releases frames in sensor time (ReplayCanInput).
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <optional>
#include <thread>
#include <vector>

#include <Eigen/Geometry>

#include "euroc_imu_noise.hpp"
#include "replay_can_input.hpp"
#include "vio/drivers/fake_can_bus.hpp"
#include "vio/drivers/fake_clock.hpp"
#include "vio/drivers/replay/replay_clock.hpp"
#include "vio/firmware/can_command_queue.hpp"
#include "vio/firmware/can_inbound.hpp"
#include "vio/firmware/can_inbound_receiver.hpp"
#include "vio/firmware/candump_log_reader.hpp"
#include "vio/firmware/pose_publisher.hpp"
#include "vio/rt/alloc_guard.hpp"
#include "vio/rt/clock.hpp"
#include "vio_can.h"

namespace vio::firmware {
namespace {

constexpr std::int64_t kDt = 5'000'000;  // 200 Hz
constexpr std::uint32_t kBase = 0x300;
constexpr double kYaw0 = 0.7;        // rad
constexpr double kRoll = 0.1;        // rad, untouched by set origin
constexpr double kYawRate = 0.4;     // rad/s about the world vertical

// A body turning about the world vertical at kYawRate, rolled by kRoll, moving at a constant world
// velocity: gyro and specific force are constant in the body frame.
hal::ImuSample turning(std::int64_t t_ns, std::uint64_t seq) {
  const Eigen::Matrix3d Rx = Eigen::AngleAxisd(kRoll, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Vector3d w = Rx.transpose() * Eigen::Vector3d(0, 0, kYawRate);
  const Eigen::Vector3d f = Rx.transpose() * Eigen::Vector3d(0, 0, core::kStandardGravityMps2);
  hal::ImuSample s;
  s.t_ns = t_ns;
  s.seq = seq;
  s.gyro_rps = {w.x(), w.y(), w.z()};
  s.accel_mps2 = {f.x(), f.y(), f.z()};
  return s;
}

StateSnapshot start_state(EstimatorStatus status = EstimatorStatus::tracking) {
  StateSnapshot s;
  s.t_ns = 0;
  const Eigen::Quaterniond q(Eigen::AngleAxisd(kYaw0, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(kRoll, Eigen::Vector3d::UnitX()));
  s.q_w_i = {q.x(), q.y(), q.z(), q.w()};
  s.p_w_m = {1.0, 2.0, 3.0};
  s.v_w_mps = {0.5, -0.2, 0.0};
  s.status = status;
  s.reset_counter = 4;
  for (std::size_t k = 0; k < 15; ++k) s.covariance[k * 15 + k] = 1e-4;
  return s;
}

double yaw_of(const std::array<double, 4>& q_xyzw) {
  const Eigen::Matrix3d R = Eigen::Quaterniond(q_xyzw[3], q_xyzw[0], q_xyzw[1], q_xyzw[2]).toRotationMatrix();
  return std::atan2(R(1, 0), R(0, 0));
}
Eigen::Vector3d vec(const std::array<double, 3>& a) { return {a[0], a[1], a[2]}; }
Eigen::Quaterniond quat(const std::array<double, 4>& q) { return {q[3], q[0], q[1], q[2]}; }

struct Ack {
  std::uint8_t command, token, result;
  std::size_t frame_index;  // position among all frames sent
};
struct Sent {
  std::vector<Ack> acks;
  std::vector<std::uint8_t> state_reset_counter;  // of each VIO_State, in order
  std::vector<std::size_t> state_index;           // frame index of each VIO_State
  std::vector<vio_can_velocity> velocity;
};
Sent drain(drivers::FakeCanBus& bus) {
  Sent s;
  hal::CanFrame f;
  for (std::size_t k = 0; bus.pop_sent(f); ++k) {
    if (f.id == kBase + VIO_CAN_OFFSET_COMMAND_ACK) {
      EXPECT_EQ(f.len, 8U);
      vio_can_command_ack a{};
      vio_can_command_ack_decode(f.data.data(), &a);
      s.acks.push_back(Ack{a.command, a.token, a.result, k});
    } else if (f.id == kBase + VIO_CAN_OFFSET_STATE) {
      vio_can_state st{};
      vio_can_state_decode(f.data.data(), &st);
      s.state_reset_counter.push_back(st.reset_counter);
      s.state_index.push_back(k);
    } else if (f.id == kBase + VIO_CAN_OFFSET_VELOCITY) {
      vio_can_velocity v{};
      vio_can_velocity_decode(f.data.data(), &v);
      s.velocity.push_back(v);
    }
  }
  return s;
}

CanCommand command(std::int64_t t_ns, std::uint8_t code, std::uint8_t token, bool malformed = false) {
  return CanCommand{t_ns, code, token, malformed};
}

// Two publishers on the same inputs, one with commands: the other is the reference trajectory.
struct Pair {
  drivers::FakeClock clock;
  drivers::FakeCanBus bus{clock, 8192};
  drivers::FakeCanBus ref_bus{clock, 8192};
  rt::LatestValue<StateSnapshot> channel;
  PosePublisher pub{channel, test::euroc_imu_noise(), &bus, PoseCanConfig{}};
  PosePublisher ref{channel, test::euroc_imu_noise(), &ref_bus, PoseCanConfig{}};
  CanCommandQueue queue;
  std::vector<PublishedPose> poses, ref_poses;

  Pair() { pub.connect_commands(queue, nullptr); }
  void run(std::uint64_t from, std::uint64_t to) {
    for (std::uint64_t k = from; k < to; ++k) {
      const hal::ImuSample s = turning(static_cast<std::int64_t>(k) * kDt, k);
      pub.on_imu(s, 0);
      ref.on_imu(s, 0);
    }
    PublishedPose p;
    while (pub.pop_pose(p)) poses.push_back(p);
    while (ref.pop_pose(p)) ref_poses.push_back(p);
  }
};

// After a set origin at epoch `at`, every pose is the reference's expressed in the frame of the
// reference pose at `at`: p' = Rz(-yaw0) (p - p0), q' = Rz(-yaw0) q.
void expect_in_origin_frame(const Pair& t, std::size_t at, std::size_t end) {
  const PublishedPose& o = t.ref_poses[at];
  const double yaw0 = yaw_of(o.q_w_i);
  const Eigen::Matrix3d Rz = Eigen::AngleAxisd(-yaw0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  for (std::size_t k = at; k < end; ++k) {
    const Eigen::Vector3d want_p = Rz * (vec(t.ref_poses[k].p_w_m) - vec(o.p_w_m));
    EXPECT_LT((vec(t.poses[k].p_w_m) - want_p).norm(), 1e-9) << "epoch " << k;
    const Eigen::Quaterniond want_q(Rz * quat(t.ref_poses[k].q_w_i).toRotationMatrix());
    EXPECT_LT(want_q.angularDistance(quat(t.poses[k].q_w_i)), 1e-9) << "epoch " << k;
    // Roll and pitch are untouched: the body's view of the vertical is the same.
    const Eigen::Vector3d up = quat(t.poses[k].q_w_i).toRotationMatrix().transpose() * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d up_ref = quat(t.ref_poses[k].q_w_i).toRotationMatrix().transpose() * Eigen::Vector3d::UnitZ();
    EXPECT_LT((up - up_ref).norm(), 1e-9) << "epoch " << k;
  }
}

TEST(CanCommands, SetOriginMakesTheCurrentPoseTheOriginAndKeepsTheRelativeMotion) {
  Pair t;
  t.channel.publish(start_state());
  t.run(0, 50);
  // Received between epochs 49 and 50: acts at 50, the first epoch sampled after it.
  ASSERT_TRUE(t.queue.push(command(49 * kDt + 1, VIO_CAN_COMMAND_SET_ORIGIN, 0x5A)));
  t.run(50, 120);
  ASSERT_EQ(t.poses.size(), 120U);
  ASSERT_EQ(t.ref_poses.size(), 120U);
  for (std::size_t k = 0; k < 50; ++k) {
    EXPECT_LT((vec(t.poses[k].p_w_m) - vec(t.ref_poses[k].p_w_m)).norm(), 1e-12) << "before the command, epoch " << k;
    EXPECT_EQ(t.poses[k].reset_counter, 4U);
  }
  // The pose at the command is the origin, heading 0.
  EXPECT_LT(vec(t.poses[50].p_w_m).norm(), 1e-12);
  EXPECT_NEAR(yaw_of(t.poses[50].q_w_i), 0.0, 1e-12);
  EXPECT_GT(std::abs(yaw_of(t.ref_poses[50].q_w_i)), 0.5) << "the reference must have a heading to remove";
  expect_in_origin_frame(t, 50, 120);
  // 70 epochs later the body has moved (0.54 m/s for 0.35 s) and turned: relative motion kept.
  EXPECT_NEAR(vec(t.poses[119].p_w_m).norm(), (vec(t.ref_poses[119].p_w_m) - vec(t.ref_poses[50].p_w_m)).norm(), 1e-9);
  EXPECT_GT(vec(t.poses[119].p_w_m).norm(), 0.15);
  // The world frame moved: the ResetCounter is the estimator's (4) + 1 origin change.
  for (std::size_t k = 50; k < 120; ++k) EXPECT_EQ(t.poses[k].reset_counter, 5U) << "epoch " << k;
  EXPECT_EQ(t.ref_poses[119].reset_counter, 4U);

  const Sent sent = drain(t.bus);
  const Sent ref = drain(t.ref_bus);
  ASSERT_EQ(sent.acks.size(), 1U);
  EXPECT_EQ(sent.acks[0].command, VIO_CAN_COMMAND_SET_ORIGIN);
  EXPECT_EQ(sent.acks[0].token, 0x5A);
  EXPECT_EQ(sent.acks[0].result, VIO_CAN_RESULT_ACCEPTED);
  ASSERT_EQ(sent.state_reset_counter.size(), 120U);
  // The ack goes out just before the frames of the first epoch in the new frame.
  EXPECT_GT(sent.acks[0].frame_index, sent.state_index[49]);
  EXPECT_LT(sent.acks[0].frame_index, sent.state_index[50]);
  EXPECT_EQ(sent.state_reset_counter[49], 4U);
  EXPECT_EQ(sent.state_reset_counter[50], 5U);
  // World velocity rotated by Rz(-yaw0) (VIO_Velocity every 4th epoch, 1 mm/s resolution).
  ASSERT_EQ(sent.velocity.size(), ref.velocity.size());
  const Eigen::Matrix3d Rz =
      Eigen::AngleAxisd(-yaw_of(t.ref_poses[50].q_w_i), Eigen::Vector3d::UnitZ()).toRotationMatrix();
  for (std::size_t k = 14; k < sent.velocity.size(); ++k) {  // epochs 56, 60, ...: after the command
    const Eigen::Vector3d v(sent.velocity[k].vel_x_mps, sent.velocity[k].vel_y_mps, sent.velocity[k].vel_z_mps);
    const Eigen::Vector3d v_ref(ref.velocity[k].vel_x_mps, ref.velocity[k].vel_y_mps, ref.velocity[k].vel_z_mps);
    EXPECT_LT((v - Rz * v_ref).norm(), 2e-3) << "velocity frame " << k;
    EXPECT_GT(v_ref.norm(), 0.5);
  }
  EXPECT_EQ(t.pub.stats().origin_changes, 1U);
  EXPECT_EQ(t.pub.stats().commands_accepted, 1U);
  EXPECT_EQ(t.pub.stats().acks_sent, 1U);
}

// The heading a set origin zeroes is that of the vehicle's forward axis: with the EuRoC-style
// mounting (body x up, body z forward, as vio-sim's robots) the Euler yaw of body x is noise, and the
// new frame's x axis must be the direction the robot drives.
TEST(CanCommands, SetOriginZeroesTheHeadingOfTheForwardAxis) {
  drivers::FakeClock clock;
  drivers::FakeCanBus bus{clock, 8192};
  rt::LatestValue<StateSnapshot> channel;
  PosePublisher pub{channel, test::euroc_imu_noise(), &bus, PoseCanConfig{}};
  CanCommandQueue queue;
  pub.connect_commands(queue, nullptr, 1'000'000'000, Eigen::Vector3d::UnitZ());
  // Columns: body x -> world up, body y -> world -y, body z -> world x; then 2 deg of tilt, then a
  // heading of 40 deg.
  Eigen::Matrix3d mount;
  mount << 0, 0, 1, 0, -1, 0, 1, 0, 0;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(40.0 * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
                            Eigen::AngleAxisd(2.0 * M_PI / 180.0, Eigen::Vector3d::UnitX()).toRotationMatrix() * mount;
  StateSnapshot st = start_state();
  const Eigen::Quaterniond q(R);
  st.q_w_i = {q.x(), q.y(), q.z(), q.w()};
  channel.publish(st);
  hal::ImuSample still;
  still.accel_mps2 = {core::kStandardGravityMps2, 0.0, 0.0};  // body x up (the tilt aside)
  for (std::uint64_t k = 0; k < 10; ++k) {
    still.t_ns = static_cast<std::int64_t>(k) * kDt;
    still.seq = k;
    if (k == 5) {
      ASSERT_TRUE(queue.push(command(4 * kDt + 1, VIO_CAN_COMMAND_SET_ORIGIN, 1)));
    }
    pub.on_imu(still, 0);
  }
  std::vector<PublishedPose> poses;
  PublishedPose p;
  while (pub.pop_pose(p)) poses.push_back(p);
  ASSERT_EQ(poses.size(), 10U);
  const Eigen::Vector3d f_before = quat(poses[4].q_w_i) * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d f_after = quat(poses[5].q_w_i) * Eigen::Vector3d::UnitZ();
  EXPECT_NEAR(std::atan2(f_before.y(), f_before.x()), 40.0 * M_PI / 180.0, 1e-3);
  EXPECT_NEAR(std::atan2(f_after.y(), f_after.x()), 0.0, 1e-9) << "forward after the set origin: " << f_after.transpose();
  EXPECT_LT(vec(poses[5].p_w_m).norm(), 1e-9);
  // Tilt untouched: body x still 2 deg off the vertical.
  EXPECT_NEAR((quat(poses[5].q_w_i) * Eigen::Vector3d::UnitX()).z(), std::cos(2.0 * M_PI / 180.0), 1e-9);
}

TEST(CanCommands, SetOriginsCompose) {
  Pair t;
  t.channel.publish(start_state());
  t.run(0, 30);
  ASSERT_TRUE(t.queue.push(command(29 * kDt + 1, VIO_CAN_COMMAND_SET_ORIGIN, 1)));
  t.run(30, 80);
  ASSERT_TRUE(t.queue.push(command(79 * kDt + 1, VIO_CAN_COMMAND_SET_ORIGIN, 2)));
  t.run(80, 140);
  expect_in_origin_frame(t, 30, 80);
  // The second is relative to the pose at its own epoch: expressed in the first origin's frame, that
  // is the same as relative to the reference pose there.
  expect_in_origin_frame(t, 80, 140);
  EXPECT_LT(vec(t.poses[80].p_w_m).norm(), 1e-12);
  EXPECT_NEAR(yaw_of(t.poses[80].q_w_i), 0.0, 1e-12);
  EXPECT_EQ(t.poses[79].reset_counter, 5U);
  EXPECT_EQ(t.poses[80].reset_counter, 6U);
  const Sent sent = drain(t.bus);
  ASSERT_EQ(sent.acks.size(), 2U);
  EXPECT_EQ(sent.acks[1].token, 2U);
  EXPECT_EQ(sent.acks[1].result, VIO_CAN_RESULT_ACCEPTED);
}

// ResetCounter wraps at 256 like the estimator's own count.
TEST(CanCommands, ResetCounterWrapsWithOriginChanges) {
  Pair t;
  StateSnapshot s = start_state();
  s.reset_counter = 255;
  t.channel.publish(s);
  t.run(0, 5);
  ASSERT_TRUE(t.queue.push(command(4 * kDt + 1, VIO_CAN_COMMAND_SET_ORIGIN, 9)));
  t.run(5, 10);
  EXPECT_EQ(t.poses[4].reset_counter, 255U);
  EXPECT_EQ(t.poses[5].reset_counter, 0U);
}

TEST(CanCommands, SetOriginIsRejectedWithoutAValidPose) {
  drivers::FakeClock clock;
  drivers::FakeCanBus bus(clock, 8192);
  rt::LatestValue<StateSnapshot> channel;
  PosePublisher pub(channel, test::euroc_imu_noise(), &bus, PoseCanConfig{});
  CanCommandQueue queue;
  pub.connect_commands(queue, nullptr);
  std::uint64_t k = 0;
  auto run = [&](std::uint64_t n) {
    for (const std::uint64_t end = k + n; k < end; ++k) pub.on_imu(turning(static_cast<std::int64_t>(k) * kDt, k), 0);
  };
  // No state yet.
  ASSERT_TRUE(queue.push(command(-1, VIO_CAN_COMMAND_SET_ORIGIN, 1)));
  run(3);
  // The estimator says initialising (re-initialising after a reset), then lost.
  channel.publish(start_state(EstimatorStatus::initialising));
  run(3);
  ASSERT_TRUE(queue.push(command(static_cast<std::int64_t>(k - 1) * kDt, VIO_CAN_COMMAND_SET_ORIGIN, 2)));
  run(3);
  StateSnapshot lost = start_state(EstimatorStatus::lost);
  lost.t_ns = static_cast<std::int64_t>(k - 1) * kDt;
  channel.publish(lost);
  run(1);
  ASSERT_TRUE(queue.push(command(static_cast<std::int64_t>(k - 1) * kDt, VIO_CAN_COMMAND_SET_ORIGIN, 3)));
  run(3);
  // Tracking again: accepted.
  StateSnapshot ok = start_state(EstimatorStatus::inertial_only);
  ok.t_ns = static_cast<std::int64_t>(k - 1) * kDt;
  channel.publish(ok);
  run(1);
  ASSERT_TRUE(queue.push(command(static_cast<std::int64_t>(k - 1) * kDt, VIO_CAN_COMMAND_SET_ORIGIN, 4)));
  run(3);
  const Sent sent = drain(bus);
  ASSERT_EQ(sent.acks.size(), 4U);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(sent.acks[i].token, i + 1);
    EXPECT_EQ(sent.acks[i].command, VIO_CAN_COMMAND_SET_ORIGIN);
    EXPECT_EQ(sent.acks[i].result, VIO_CAN_RESULT_REJECTED) << "ack " << i;
  }
  EXPECT_EQ(sent.acks[3].result, VIO_CAN_RESULT_ACCEPTED);
  // Rejected ones do not move the frame: the counter is the estimator's until the accepted one.
  ASSERT_GE(sent.state_reset_counter.size(), 2U);
  EXPECT_EQ(sent.state_reset_counter[sent.state_reset_counter.size() - 4], 4U);
  EXPECT_EQ(sent.state_reset_counter.back(), 5U);
  const PosePublisherStats st = pub.stats();
  EXPECT_EQ(st.commands_rejected, 3U);
  EXPECT_EQ(st.commands_accepted, 1U);
  EXPECT_EQ(st.origin_changes, 1U);
}

class CountingReset final : public ResetRequestTarget {
 public:
  explicit CountingReset(bool take) : take_(take) {}
  bool request_reset(std::int64_t t_ns) noexcept override {
    ++calls;
    last_t_ns = t_ns;
    return take_;
  }
  std::int64_t last_t_ns = 0;
  int calls = 0;

 private:
  bool take_;
};

TEST(CanCommands, ResetUnknownAndMalformedAreAnswered) {
  drivers::FakeClock clock;
  drivers::FakeCanBus bus(clock, 8192);
  rt::LatestValue<StateSnapshot> channel;
  channel.publish(start_state());
  PosePublisher pub(channel, test::euroc_imu_noise(), &bus, PoseCanConfig{});
  CanCommandQueue queue;
  CountingReset taking(true);
  pub.connect_commands(queue, &taking);
  ASSERT_TRUE(queue.push(command(0, VIO_CAN_COMMAND_RESET, 11)));
  ASSERT_TRUE(queue.push(command(0, 7, 12)));                          // no such command
  ASSERT_TRUE(queue.push(command(0, VIO_CAN_COMMAND_RESET, 0, true)));  // DLC 1: no token
  ASSERT_TRUE(queue.push(command(0, 0, 0, true)));                      // DLC 0
  pub.on_imu(turning(kDt, 1), 0);
  EXPECT_EQ(taking.calls, 1);
  EXPECT_EQ(taking.last_t_ns, 0) << "the reset is asked for with the command's reception time";
  // A target that refuses (InertialOnlyEstimator), and none at all.
  CountingReset refusing(false);
  pub.connect_commands(queue, &refusing);
  ASSERT_TRUE(queue.push(command(kDt, VIO_CAN_COMMAND_RESET, 13)));
  pub.on_imu(turning(2 * kDt, 2), 0);
  EXPECT_EQ(refusing.calls, 1);
  pub.connect_commands(queue, nullptr);
  ASSERT_TRUE(queue.push(command(2 * kDt, VIO_CAN_COMMAND_RESET, 14)));
  pub.on_imu(turning(3 * kDt, 3), 0);

  const Sent sent = drain(bus);
  ASSERT_EQ(sent.acks.size(), 6U);
  const std::uint8_t want[6][3] = {{VIO_CAN_COMMAND_RESET, 11, VIO_CAN_RESULT_ACCEPTED},
                                   {7, 12, VIO_CAN_RESULT_UNKNOWN_COMMAND},
                                   {VIO_CAN_COMMAND_RESET, 0, VIO_CAN_RESULT_MALFORMED},
                                   {0, 0, VIO_CAN_RESULT_MALFORMED},
                                   {VIO_CAN_COMMAND_RESET, 13, VIO_CAN_RESULT_REJECTED},
                                   {VIO_CAN_COMMAND_RESET, 14, VIO_CAN_RESULT_REJECTED}};
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(sent.acks[i].command, want[i][0]) << "ack " << i;
    EXPECT_EQ(sent.acks[i].token, want[i][1]) << "ack " << i;
    EXPECT_EQ(sent.acks[i].result, want[i][2]) << "ack " << i;
  }
  const PosePublisherStats st = pub.stats();
  EXPECT_EQ(st.commands_accepted, 1U);
  EXPECT_EQ(st.commands_unknown, 1U);
  EXPECT_EQ(st.commands_malformed, 2U);
  EXPECT_EQ(st.commands_rejected, 2U);
  EXPECT_EQ(st.acks_sent, 6U);
  EXPECT_EQ(st.origin_changes, 0U);
  EXPECT_EQ(sent.state_reset_counter.back(), 4U) << "a reset moves the frame only when the estimator resets";
}

// A command waits for the first epoch sampled after it; one stamped implausibly far ahead of the IMU
// (more than the hold bound) is acted on at once; without a bus the ack is counted failed.
TEST(CanCommands, CommandsWaitForTheirTimeWithinTheHoldBound) {
  rt::LatestValue<StateSnapshot> channel;
  channel.publish(start_state());
  drivers::FakeClock clock;
  drivers::FakeCanBus bus(clock, 8192);
  PosePublisher pub(channel, test::euroc_imu_noise(), &bus, PoseCanConfig{});
  CanCommandQueue queue;
  pub.connect_commands(queue, nullptr, 1'000'000'000);
  ASSERT_TRUE(queue.push(command(10 * kDt, 9, 1)));  // exactly at epoch 10: acts at 11
  for (std::uint64_t k = 0; k <= 10; ++k) pub.on_imu(turning(static_cast<std::int64_t>(k) * kDt, k), 0);
  EXPECT_EQ(drain(bus).acks.size(), 0U);
  pub.on_imu(turning(11 * kDt, 11), 0);
  EXPECT_EQ(drain(bus).acks.size(), 1U);
  ASSERT_TRUE(queue.push(command(12 * kDt + 5'000'000'000, 9, 2)));  // 5 s ahead: not on this clock
  pub.on_imu(turning(12 * kDt, 12), 0);
  EXPECT_EQ(drain(bus).acks.size(), 1U);

  PosePublisher no_bus(channel, test::euroc_imu_noise(), nullptr, PoseCanConfig{});
  CanCommandQueue q2;
  no_bus.connect_commands(q2, nullptr);
  ASSERT_TRUE(q2.push(command(0, VIO_CAN_COMMAND_SET_ORIGIN, 3)));
  no_bus.on_imu(turning(kDt, 1), 0);
  EXPECT_EQ(no_bus.stats().acks_failed, 1U);
  EXPECT_EQ(no_bus.stats().commands_accepted, 1U);
}

TEST(CanCommands, HandlingCommandsAllocatesNothing) {
  ASSERT_TRUE(rt::alloc_guard::replacement_active());
  drivers::FakeClock clock;
  drivers::FakeCanBus bus(clock, 8192);
  rt::LatestValue<StateSnapshot> channel;
  channel.publish(start_state());
  PosePublisher pub(channel, test::euroc_imu_noise(), &bus, PoseCanConfig{});
  CanCommandQueue queue;
  CountingReset reset(true);
  pub.connect_commands(queue, &reset);
  pub.on_imu(turning(0, 0), 0);
  rt::AllocGuard guard;
  for (std::uint64_t k = 1; k < 200; ++k) {
    if (k % 10 == 0) {
      (void)queue.push(command(static_cast<std::int64_t>(k - 1) * kDt, static_cast<std::uint8_t>(1 + k % 3),
                               static_cast<std::uint8_t>(k)));
    }
    pub.on_imu(turning(static_cast<std::int64_t>(k) * kDt, k), 0);
    hal::CanFrame f;
    while (bus.pop_sent(f)) {
    }
  }
  EXPECT_EQ(guard.allocations(), 0U);
  EXPECT_EQ(pub.stats().acks_sent, 19U);
}

// ---- the receive thread -----------------------------------------------------------------------

hal::CanFrame frame(std::uint32_t id, std::initializer_list<std::uint8_t> bytes, std::int64_t t_ns) {
  hal::CanFrame f;
  f.id = id;
  f.t_ns = t_ns;
  f.len = static_cast<std::uint8_t>(bytes.size());
  std::size_t k = 0;
  for (std::uint8_t b : bytes) f.data[k++] = b;
  return f;
}
hal::CanFrame wheel(double speed, double yaw_rate, std::uint8_t counter, std::int64_t t_ns) {
  const vio_can_wheel_speed w{speed, yaw_rate, counter};
  hal::CanFrame f;
  f.id = kBase + VIO_CAN_OFFSET_WHEEL_SPEED;
  f.len = 8;
  f.t_ns = t_ns;
  (void)vio_can_wheel_speed_encode(&w, f.data.data());
  return f;
}

class RecordingWheel final : public WheelSpeedObserver {
 public:
  void on_wheel_speed(const WheelSpeedSample& s) noexcept override {
    if (n < samples.size()) samples[n] = s;
    ++n;
  }
  std::array<WheelSpeedSample, 16> samples{};
  std::size_t n = 0;
};

TEST(InboundCanReceiver, DispatchesCommandsAndWheelSpeedsAndCountsGaps) {
  drivers::FakeClock clock;
  drivers::FakeCanBus bus(clock, 64, 64);
  CanCommandQueue queue;
  RecordingWheel observer;
  InboundCanReceiverConfig cfg;
  cfg.base_id = kBase;
  InboundCanReceiver rx(bus, queue, cfg, &observer);
  ASSERT_TRUE(bus.script_receive(frame(0x320, {VIO_CAN_COMMAND_SET_ORIGIN, 0x42}, 1000)));
  ASSERT_TRUE(bus.script_receive(frame(0x123, {1, 2, 3}, 2000)));                    // not ours
  ASSERT_TRUE(bus.script_receive(frame(0x320, {VIO_CAN_COMMAND_RESET}, 3000)));      // DLC 1
  ASSERT_TRUE(bus.script_receive(wheel(1.25, -0.125, 10, 4000)));
  ASSERT_TRUE(bus.script_receive(wheel(1.5, 0.0, 11, 5000)));
  ASSERT_TRUE(bus.script_receive(wheel(1.5, 0.0, 14, 6000)));                         // 12, 13 lost
  ASSERT_TRUE(bus.script_receive(frame(0x322, {1, 2, 3, 4}, 7000)));                 // DLC 4 < 5
  ASSERT_TRUE(bus.script_receive(wheel(2.0, 0.0, 2, 8000)));                          // 15..255, 0, 1: 243 lost
  for (int k = 0; k < 10; ++k) rx.poll_once(1'000'000);
  const InboundCanStats s = rx.stats();
  EXPECT_EQ(s.frames, 8U);
  EXPECT_EQ(s.not_ours, 1U);
  EXPECT_EQ(s.commands_received, 2U);
  EXPECT_EQ(s.commands_malformed, 1U);
  EXPECT_EQ(s.wheel_speed_received, 4U);
  EXPECT_EQ(s.wheel_speed_malformed, 1U);
  EXPECT_EQ(s.wheel_speed_lost, 2U + 243U);
  const CanCommand* c = queue.front();
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->command, VIO_CAN_COMMAND_SET_ORIGIN);
  EXPECT_EQ(c->token, 0x42);
  EXPECT_EQ(c->t_ns, 1000);
  EXPECT_FALSE(c->malformed);
  queue.pop();
  c = queue.front();
  ASSERT_NE(c, nullptr);
  EXPECT_TRUE(c->malformed);
  EXPECT_EQ(c->token, 0U);
  queue.pop();
  EXPECT_EQ(queue.front(), nullptr);
  ASSERT_EQ(observer.n, 4U);
  EXPECT_EQ(observer.samples[0].t_ns, 4000);
  EXPECT_DOUBLE_EQ(observer.samples[0].speed_mps, 1.25);
  EXPECT_DOUBLE_EQ(observer.samples[0].yaw_rate_rps, -0.125);
  EXPECT_DOUBLE_EQ(observer.samples[3].speed_mps, 2.0);
}

// A publisher that stops draining: the receiver never blocks on the full queue, it drops the
// command (no ack will come) and counts it; the queued ones keep their order.
TEST(InboundCanReceiver, AFullCommandQueueDropsAndCounts) {
  drivers::FakeClock clock;
  drivers::FakeCanBus bus(clock, 64, 128);
  CanCommandQueue queue;
  InboundCanReceiverConfig cfg;
  cfg.base_id = kBase;
  InboundCanReceiver rx(bus, queue, cfg);
  constexpr int kSent = 80;
  for (int k = 0; k < kSent; ++k) {
    ASSERT_TRUE(bus.script_receive(frame(0x320, {VIO_CAN_COMMAND_RESET, static_cast<std::uint8_t>(k)}, 1000 + k)));
  }
  for (int k = 0; k < kSent + 5; ++k) rx.poll_once(1'000'000);
  const InboundCanStats s = rx.stats();
  EXPECT_EQ(s.commands_received, static_cast<std::uint64_t>(kSent));
  ASSERT_GT(s.commands_dropped, 0U);
  std::uint64_t queued = 0;
  for (const CanCommand* c = queue.front(); c != nullptr; c = queue.front()) {
    EXPECT_EQ(c->token, static_cast<std::uint8_t>(queued));
    queue.pop();
    ++queued;
  }
  EXPECT_EQ(queued + s.commands_dropped, static_cast<std::uint64_t>(kSent));
}

TEST(InboundCanReceiver, DisabledInputsAreIgnoredAndCounted) {
  drivers::FakeClock clock;
  drivers::FakeCanBus bus(clock, 64, 64);
  CanCommandQueue queue;
  RecordingWheel observer;
  InboundCanReceiverConfig cfg;
  cfg.commands = false;
  cfg.wheel_speed = false;
  InboundCanReceiver rx(bus, queue, cfg, &observer);
  ASSERT_TRUE(bus.script_receive(frame(0x320, {VIO_CAN_COMMAND_RESET, 1}, 10)));
  ASSERT_TRUE(bus.script_receive(wheel(1.0, 0.0, 1, 20)));
  for (int k = 0; k < 3; ++k) rx.poll_once(1'000'000);
  EXPECT_TRUE(queue.empty()) << "commands disabled: nothing for the publisher, so no ack";
  EXPECT_EQ(observer.n, 0U);
  EXPECT_EQ(rx.stats().commands_received, 1U);
  EXPECT_EQ(rx.stats().commands_ignored, 1U);
  EXPECT_EQ(rx.stats().wheel_speed_ignored, 1U);
  EXPECT_EQ(rx.stats().wheel_speed_received, 0U);

  // And end to end through the publisher: no ack goes out.
  rt::LatestValue<StateSnapshot> channel;
  channel.publish(start_state());
  drivers::FakeCanBus out(clock, 4096);
  PosePublisher pub(channel, test::euroc_imu_noise(), &out, PoseCanConfig{});
  pub.connect_commands(queue, nullptr);
  pub.on_imu(turning(clock.now_ns() + kDt, 1), 0);
  EXPECT_EQ(drain(out).acks.size(), 0U);
}

TEST(InboundCanReceiver, BusErrorsAreCountedWithoutSpinning) {
  drivers::FakeClock clock;
  drivers::FakeCanBus bus(clock);
  CanCommandQueue queue;
  InboundCanReceiver rx(bus, queue, InboundCanReceiverConfig{});
  bus.set_error_state(hal::CanErrorState::bus_off);
  const std::int64_t t0 = rt::monotonic_now_ns();
  rx.poll_once(2'000'000);
  EXPECT_GE(rt::monotonic_now_ns() - t0, 2'000'000) << "a failing bus must not make the loop spin";
  EXPECT_EQ(rx.stats().bus_errors, 1U);
  EXPECT_EQ(rx.progress().loops, 1U);
  EXPECT_EQ(rx.progress().name, "vio-can-rx");
}

// On a real clock for the threads.
class MonotonicClock final : public hal::Clock {
 public:
  std::int64_t now_ns() const override { return rt::monotonic_now_ns(); }
  void sleep_until_ns(std::int64_t t_ns) override { (void)rt::sleep_until_ns(t_ns); }
};

thread_local std::optional<rt::alloc_guard::ScopedRtSection> t_section;
void mark_rt_section(bool entering) {
  if (entering) {
    t_section.emplace();
  } else {
    t_section.reset();
  }
}

// The thread's steady-state loop allocates nothing while it receives, decodes, queues and hands on;
// its progress moves (the watchdog's view) and it stops within a timeout.
TEST(InboundCanReceiver, ThreadAllocatesNothingAndReportsProgress) {
  ASSERT_TRUE(rt::alloc_guard::replacement_active());
  MonotonicClock clock;
  drivers::FakeCanBus bus(clock, 64, 64);
  CanCommandQueue queue;
  RecordingWheel observer;
  InboundCanReceiverConfig cfg;
  cfg.receive_timeout_ns = 2'000'000;
  cfg.steady_state_hook = &mark_rt_section;
  rt::alloc_guard::reset_rt_section_counters();
  InboundCanReceiver rx(bus, queue, cfg, &observer);
  const std::int64_t t0 = clock.now_ns();
  for (std::uint8_t k = 0; k < 20; ++k) {
    ASSERT_TRUE(bus.script_receive(wheel(1.0, 0.0, k, t0 + 20'000'000 + k * 2'000'000LL)));
  }
  for (std::uint8_t k = 0; k < 10; ++k) {
    ASSERT_TRUE(bus.script_receive(frame(0x320, {VIO_CAN_COMMAND_RESET, k}, t0 + 70'000'000 + k * 1'000'000LL)));
  }
  ASSERT_EQ(rx.start(), "");
  EXPECT_FALSE(rx.progress().exited);
  const std::uint64_t loops0 = rx.progress().loops;
  const std::int64_t deadline = t0 + 10'000'000'000;
  while (rx.stats().commands_received < 10 && rt::monotonic_now_ns() < deadline) rt::sleep_for_ns(1'000'000);
  rt::sleep_for_ns(10'000'000);
  EXPECT_GT(rx.progress().loops, loops0);
  const std::int64_t t_stop = rt::monotonic_now_ns();
  rx.stop();
  EXPECT_LT(rt::monotonic_now_ns() - t_stop, 1'000'000'000) << "stop waits for more than a receive timeout";
  EXPECT_TRUE(rx.progress().exited);
  EXPECT_EQ(rx.stats().wheel_speed_received, 20U);
  EXPECT_EQ(rx.stats().wheel_speed_lost, 0U);
  EXPECT_EQ(rx.stats().commands_received, 10U);
  EXPECT_EQ(queue.front() != nullptr, true);
  EXPECT_EQ(rt::alloc_guard::rt_section_allocations(), 0U) << "the receive loop allocated";
}

// Receiver thread + publisher thread (the queue's two sides) at once, with a test thread scripting
// frames and draining the bus: every command is answered exactly once, in order. (Run under TSan in
// the tsan preset.)
TEST(InboundCanReceiver, ReceiverAndPublisherThreadsHandOverEveryCommand) {
  MonotonicClock clock;
  // Room for 4 s of the publisher's epochs (7 frames per 0.5 ms): a loaded machine may keep the
  // draining main thread away for a while, and a full transmit queue would refuse the acks.
  drivers::FakeCanBus bus(clock, 1 << 16, 256);
  CanCommandQueue queue;
  InboundCanReceiverConfig cfg;
  cfg.receive_timeout_ns = 1'000'000;
  InboundCanReceiver rx(bus, queue, cfg);
  rt::LatestValue<StateSnapshot> channel;
  PosePublisher pub(channel, test::euroc_imu_noise(), &bus, PoseCanConfig{});
  CountingReset reset(true);
  pub.connect_commands(queue, &reset);
  constexpr int kCommands = 200;
  std::atomic<bool> stop{false};
  std::thread publisher([&] {
    std::uint64_t k = 0;
    while (!stop.load(std::memory_order_acquire)) {
      const std::int64_t t = rt::monotonic_now_ns();
      if (k == 5) {
        StateSnapshot s = start_state();
        s.t_ns = t - 1;
        channel.publish(s);
      }
      pub.on_imu(turning(t, k++), t);
      rt::sleep_for_ns(500'000);
    }
  });
  ASSERT_EQ(rx.start(), "");
  std::vector<Ack> acks;
  hal::CanFrame f;
  std::size_t frames_seen = 0;
  auto take = [&] {
    while (bus.pop_sent(f)) {
      ++frames_seen;
      if (f.id == kBase + VIO_CAN_OFFSET_COMMAND_ACK) {
        vio_can_command_ack a{};
        vio_can_command_ack_decode(f.data.data(), &a);
        acks.push_back(Ack{a.command, a.token, a.result, frames_seen});
      }
    }
  };
  // Back-pressure: at most kInFlight commands scripted and not yet acknowledged, half the queue's 64,
  // so the queue can never be full, however slowly the publisher thread runs (a loaded CI machine
  // let it fall behind: 193 of 200 acks; under qemu 66). This tests the hand-over, not throughput:
  // drops at a full queue are by design and tested in CanCommandQueue's own cases.
  constexpr std::size_t kInFlight = 32;
  const std::int64_t deadline = rt::monotonic_now_ns() + 120'000'000'000;
  for (int k = 0; k < kCommands; ++k) {
    const std::uint8_t code = k % 4 == 3 ? std::uint8_t{9} : static_cast<std::uint8_t>(1 + k % 2);
    while (static_cast<std::size_t>(k) >= acks.size() + kInFlight && rt::monotonic_now_ns() < deadline) {
      take();
      rt::sleep_for_ns(200'000);
    }
    while (!bus.script_receive(frame(0x320, {code, static_cast<std::uint8_t>(k)}, clock.now_ns()))) take();
    take();
    if (k % 8 == 0) rt::sleep_for_ns(200'000);
  }
  while (acks.size() < static_cast<std::size_t>(kCommands) && rt::monotonic_now_ns() < deadline) {
    take();
    rt::sleep_for_ns(1'000'000);
  }
  rx.stop();
  stop.store(true, std::memory_order_release);
  publisher.join();
  take();
  EXPECT_EQ(pub.stats().acks_failed, 0U);
  ASSERT_EQ(acks.size(), static_cast<std::size_t>(kCommands));
  for (int k = 0; k < kCommands; ++k) EXPECT_EQ(acks[static_cast<std::size_t>(k)].token, static_cast<std::uint8_t>(k));
  const PosePublisherStats st = pub.stats();
  EXPECT_EQ(st.commands_accepted + st.commands_rejected + st.commands_unknown, static_cast<std::uint64_t>(kCommands));
  EXPECT_EQ(st.commands_unknown, static_cast<std::uint64_t>(kCommands / 4));
  EXPECT_EQ(rx.stats().commands_dropped, 0U);
  EXPECT_EQ(reset.calls, kCommands / 2);
}

// ---- --can-in: the log reader and the replay input ---------------------------------------------

TEST(CandumpLogReader, ReadsWhatCandumpWritesAndNamesTheLineOfAnError) {
  const CandumpLog log = parse_candump_log(
      "(1700000000.123456) can0 320#0105\n"
      "\n"
      "(1700000000.2) vcan0 12345678#DEADBEEF\r\n"
      "(1700000000.200000001) can0 310##1" "00112233445566778899AABB\n"
      "(1700000000.3) can0 123#R\n"
      "(1700000000.4) can0 20000080#0000000000000000\n"
      "(1700000001) can0 322#11.22.33.44.55\n",
      "in.log");
  ASSERT_EQ(log.frames.size(), 4U);
  EXPECT_EQ(log.skipped, 2U);
  EXPECT_EQ(log.frames[0].t_ns, 1'700'000'000'123'456'000);
  EXPECT_EQ(log.frames[0].id, 0x320U);
  EXPECT_FALSE(log.frames[0].extended);
  ASSERT_EQ(log.frames[0].len, 2U);
  EXPECT_EQ(log.frames[0].data[0], 0x01);
  EXPECT_EQ(log.frames[0].data[1], 0x05);
  EXPECT_TRUE(log.frames[1].extended);
  EXPECT_EQ(log.frames[1].id, 0x12345678U);
  EXPECT_EQ(log.frames[1].t_ns, 1'700'000'000'200'000'000);
  EXPECT_TRUE(log.frames[2].fd);
  EXPECT_TRUE(log.frames[2].brs);
  EXPECT_EQ(log.frames[2].len, 12U);
  EXPECT_EQ(log.frames[2].t_ns, 1'700'000'000'200'000'001);
  EXPECT_EQ(log.frames[3].len, 5U);
  EXPECT_EQ(log.frames[3].data[4], 0x55);

  const auto error_of = [](const char* text) {
    try {
      (void)parse_candump_log(text, "cmds.log");
    } catch (const CandumpLogError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(error_of("(1.0) can0 320#01\n(0.5) can0 320#01\n").rfind("cmds.log:2: time stamp (0.5) earlier than the one on line 1", 0), 0U)
      << error_of("(1.0) can0 320#01\n(0.5) can0 320#01\n");
  EXPECT_NE(error_of("(1.0) can0\n").find("cmds.log:1: 2 fields"), std::string::npos);
  EXPECT_NE(error_of("\n(1.0) can0 3200#01\n").find("cmds.log:2: identifier '3200' of 4 hex digits"), std::string::npos);
  EXPECT_NE(error_of("(x) can0 320#01\n").find("cmds.log:1: time stamp '(x)'"), std::string::npos);
  EXPECT_NE(error_of("(1.0) can0 320#0\n").find("not whole hex pairs"), std::string::npos);
  EXPECT_NE(error_of("(1.0) can0 320#001122334455667788\n").find("longer than 8 bytes"), std::string::npos);
  EXPECT_NE(error_of("(1.0) can0 900#01\n").find("beyond 11 bits"), std::string::npos);
  EXPECT_NE(error_of("(1.0) can0 310##1001122334455667788\n").find("CAN FD payload of 9 bytes"), std::string::npos);
  EXPECT_NE(error_of("(1.0) can0 320\n").find("without '#'"), std::string::npos);
  EXPECT_NE(error_of("1.0 can0 320#01\n").find("expected a time stamp"), std::string::npos);
  try {
    (void)read_candump_log("/nonexistent/cmds.log");
    ADD_FAILURE() << "no error for a missing file";
  } catch (const CandumpLogError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/cmds.log"), std::string::npos);
  }
}

// Max speed: a frame is handed out once the IMU has handed out every sample up to its stamp, and the
// IMU may not pass the stamp until the receiver is back for the next frame.
TEST(ReplayCanInput, MaxSpeedReleasesFramesAtTheImuWatermarkAndHoldsTheImu) {
  drivers::ReplayClockOptions o;
  o.speed = drivers::ReplayClockOptions::kMaxSpeed;
  o.max_imu_lead_ns = 100'000'000;
  drivers::ReplayClock clock(o);
  std::vector<hal::CanFrame> frames{frame(0x320, {1, 1}, 1'000'000'000), frame(0x320, {2, 2}, 1'500'000'000)};
  ReplayCanInput in(frames, clock);
  EXPECT_EQ(clock.imu_limit_ns(), 1'000'000'000) << "the IMU may go up to the first frame's stamp";
  clock.publish_imu_complete(999'999'999);
  hal::CanFrame f;
  EXPECT_EQ(in.receive(f, 2'000'000), hal::IoStatus::timeout);
  clock.publish_imu_complete(1'000'000'000);
  ASSERT_EQ(in.receive(f, 2'000'000), hal::IoStatus::ok);
  EXPECT_EQ(f.t_ns, 1'000'000'000);
  EXPECT_EQ(f.data[1], 1U);
  EXPECT_EQ(clock.imu_limit_ns(), 1'000'000'000) << "released before the receiver dispatched the frame";
  clock.publish_imu_complete(1'200'000'000);
  EXPECT_EQ(in.receive(f, 1'000'000), hal::IoStatus::timeout);  // back: the hold moves on
  EXPECT_EQ(clock.imu_limit_ns(), 1'500'000'000);
  clock.publish_imu_complete(1'600'000'000);
  ASSERT_EQ(in.receive(f, 1'000'000), hal::IoStatus::ok);
  EXPECT_EQ(f.data[0], 2U);
  EXPECT_EQ(in.receive(f, 1'000'000), hal::IoStatus::timeout);
  EXPECT_EQ(clock.imu_limit_ns(), drivers::ReplayClock::kInfinity) << "after the last frame nothing holds the IMU";
  EXPECT_EQ(in.send(f), hal::IoStatus::no_device);
  EXPECT_EQ(in.stats().rx_frames, 2U);
}

TEST(ReplayCanInput, PacedWaitsForTheDatasetTime) {
  drivers::ReplayClockOptions o;
  o.speed = 1.0;
  drivers::ReplayClock clock(o);
  std::vector<hal::CanFrame> frames{frame(0x320, {1, 1}, 1'030'000'000)};
  ReplayCanInput in(frames, clock);
  clock.anchor(1'000'000'000);
  const std::int64_t t0 = rt::monotonic_now_ns();
  hal::CanFrame f;
  hal::IoStatus st = hal::IoStatus::timeout;
  while (st == hal::IoStatus::timeout && rt::monotonic_now_ns() - t0 < 2'000'000'000) st = in.receive(f, 5'000'000);
  ASSERT_EQ(st, hal::IoStatus::ok);
  EXPECT_GE(clock.now_ns(), 1'030'000'000);
  EXPECT_GE(rt::monotonic_now_ns() - t0, 25'000'000) << "delivered before its time";
}

}  // namespace
}  // namespace vio::firmware
