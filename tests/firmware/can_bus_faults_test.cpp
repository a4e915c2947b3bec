// Fault matrix, CAN (issue 7): the bus refuses frames for a stretch (transmit queue full:
// would_block; bus-off; interface down) while a vio-sim recording replays at 4x real time through
// the pipeline, InertialOnlyEstimator and PosePublisher -> FakeCanBus. The pipeline must never block
// (no IMU sample dropped, an epoch for every sample), every refused frame must be counted failed,
// nothing may be sent while the bus refuses, and the frames must flow again once the bus is back.
#include <gtest/gtest.h>

#include <array>

#include "fault_case_support.hpp"
#include "vio/drivers/fake_can_bus.hpp"
#include "vio/firmware/inertial_only_estimator.hpp"

namespace vio::firmware {
namespace {
using namespace test;

enum class Outage { queue_full, bus_off, down };

struct Phase {
  Outage what;
  std::uint64_t begin_epoch, end_epoch;  // publisher epochs at which the outage starts and ends
  PosePublisherStats at_begin{}, at_end{};
  hal::CanStats bus_at_begin{}, bus_at_end{};
  bool begun = false, ended = false;
};

const char* name_of(Outage o) {
  switch (o) {
    case Outage::queue_full: return "transmit queue full (would_block)";
    case Outage::bus_off: return "bus-off";
    case Outage::down: return "interface down";
  }
  return "?";
}

TEST(CanBusFaults, PipelineNeverBlocksRefusedFramesAreCountedAndTheBusRecovers) {
  tools::SimulationConfig c = fault_sim_config("", 10.0, 4, 21);
  c.camera_rate_hz = 5.0;  // the CAN path is under test; the camera only has to feed its thread
  c.photometric.blur_max_subframes = 1;
  const fs::path dir = fs::path(::testing::TempDir()) /
                       ("vio_fw_can_faults_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()));
  fs::remove_all(dir);
  {
    tools::Simulator sim(c);
    tools::EurocDatasetSink sink(dir, c);
    (void)sim.run(sink);
  }
  drivers::ReplayClockOptions clock_options;
  clock_options.speed = 4.0;
  clock_options.max_imu_lead_ns = 100 * kMs;
  drivers::ReplayClock clock(clock_options);
  drivers::FakeCanBus bus(clock, 4096);

  // At 200 Hz: outages of 1 s each, from 2.5 s, 4.5 s and 6.5 s of sensor time.
  std::array<Phase, 3> phases{Phase{Outage::queue_full, 500, 700}, Phase{Outage::bus_off, 900, 1100},
                              Phase{Outage::down, 1300, 1500}};
  std::uint64_t popped = 0;
  hal::CanFrame frame;
  FaultReplayOptions o;
  o.bus = &bus;
  o.clock = &clock;
  o.speed = clock_options.speed;
  o.poll = [&](const PosePublisher& publisher) {
    while (bus.pop_sent(frame)) ++popped;  // the "wire": keeps the fake's ring from filling
    const PosePublisherStats s = publisher.stats();
    for (Phase& p : phases) {
      if (!p.begun && s.epochs >= p.begin_epoch) {
        p.begun = true;
        p.at_begin = s;
        p.bus_at_begin = bus.stats();
        if (p.what == Outage::queue_full) bus.set_tx_queue_full(true);
        if (p.what == Outage::bus_off) bus.set_error_state(hal::CanErrorState::bus_off);
        if (p.what == Outage::down) bus.set_error_state(hal::CanErrorState::down);
      } else if (p.begun && !p.ended && s.epochs >= p.end_epoch) {
        bus.set_tx_queue_full(false);
        bus.set_error_state(hal::CanErrorState::active);
        p.ended = true;
        p.at_end = publisher.stats();
        p.bus_at_end = bus.stats();
      }
    }
  };
  const core::ImuNoise noise = c.imu;
  rt::LatestValue<StateSnapshot> state;
  core::StaticInitializerConfig init;
  init.window_s = 0.5;
  InertialOnlyEstimator estimator(noise, state, init);
  const FaultReplay f = replay_faulty(dir, estimator, state, noise, o);
  while (bus.pop_sent(frame)) ++popped;
  fs::remove_all(dir);

  const PosePublisherStats& pub = f.r.publisher;
  const hal::CanStats bs = bus.stats();
  // Never blocked: every sample in time (4x real time, not lossless: a blocked IMU thread drops).
  EXPECT_EQ(f.r.pipeline.imu_dropped, 0U);
  EXPECT_EQ(pub.epochs, f.r.pipeline.imu_published);
  EXPECT_EQ(pub.epochs, f.dataset_imu);
  EXPECT_EQ(pub.poses_not_queued, 0U);
  EXPECT_EQ(broken_poses(f.r), 0U);
  EXPECT_LT(max_pose_gap_s(f.r), 0.0051);
  // Every frame either went out or was counted failed, and the bus agrees.
  EXPECT_EQ(pub.can_frames_out, bs.tx_frames);
  EXPECT_EQ(popped, bs.tx_frames);
  EXPECT_EQ(pub.can_frames_failed, bs.tx_errors + bs.tx_queue_full);
  EXPECT_EQ(bs.bad_frames, 0U);

  std::string measured;
  for (const Phase& p : phases) {
    ASSERT_TRUE(p.begun && p.ended) << name_of(p.what);
    const std::uint64_t epochs = p.at_end.epochs - p.at_begin.epochs;
    const std::uint64_t failed = p.at_end.can_frames_failed - p.at_begin.can_frames_failed;
    const std::uint64_t out = p.at_end.can_frames_out - p.at_begin.can_frames_out;
    // ~200 epochs; the poll runs every millisecond, so an edge may land an epoch or a few late.
    EXPECT_GE(epochs, 150U) << name_of(p.what);
    // The poll reads the counters while the publisher may be inside an epoch: one epoch's frames
    // (<= 8) of slack at each edge.
    EXPECT_GE(failed + 16, 5 * epochs) << name_of(p.what) << ": every frame of the outage counted failed";
    EXPECT_LE(out, 16U) << name_of(p.what) << ": frames sent while the bus refused";
    if (p.what == Outage::queue_full) {
      EXPECT_EQ(p.bus_at_end.tx_queue_full - p.bus_at_begin.tx_queue_full, failed);
    } else {
      EXPECT_EQ(p.bus_at_end.tx_errors - p.bus_at_begin.tx_errors, failed);
    }
    measured += format("%s: %llu epochs, %llu frames failed, %llu sent; ", name_of(p.what),
                       static_cast<unsigned long long>(epochs), static_cast<unsigned long long>(failed),
                       static_cast<unsigned long long>(out));
  }
  // Recovery: after the last outage every epoch's frames go out again.
  const Phase& last = phases.back();
  const std::uint64_t epochs_after = pub.epochs - last.at_end.epochs;
  const std::uint64_t out_after = pub.can_frames_out - last.at_end.can_frames_out;
  const std::uint64_t failed_after = pub.can_frames_failed - last.at_end.can_frames_failed;
  // ~500 epochs of data follow the last outage; the poll may see its end a few epochs late.
  ASSERT_GE(epochs_after, 450U);
  EXPECT_GE(out_after, 5 * epochs_after);
  EXPECT_LE(failed_after, 8U);
  const double frames_per_epoch = static_cast<double>(out_after) / static_cast<double>(epochs_after);
  measured += format("after: %llu epochs, %llu frames sent (%.2f per epoch), %llu failed; IMU dropped %llu; "
                     "%.1f s wall for %.1f s of data",
                     static_cast<unsigned long long>(epochs_after), static_cast<unsigned long long>(out_after),
                     frames_per_epoch, static_cast<unsigned long long>(failed_after),
                     static_cast<unsigned long long>(f.r.pipeline.imu_dropped), f.wall_s, c.duration_s);
  fault_table_row("CAN: queue full, bus-off, interface down, 1 s each (FakeCanBus, 4x real time)",
                  "pipeline never blocks (0 IMU dropped, epoch per sample); every refused frame counted failed, none "
                  "sent; all frames flow again after",
                  measured);
}

}  // namespace
}  // namespace vio::firmware
