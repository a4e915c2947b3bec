// FakeGpioEdges and FakeGpioOutput honour the hal:: GPIO contracts: edges in order with seq,
// timeouts, lost-edge gaps, faults; outputs recorded with their time, loopback into an input.
#include <gtest/gtest.h>

#include "vio/drivers/fake_clock.hpp"
#include "vio/drivers/fake_gpio_edges.hpp"
#include "vio/drivers/fake_gpio_output.hpp"

namespace vio::drivers {
namespace {

constexpr std::int64_t us = 1'000;

TEST(FakeGpioEdges, DeliversScriptedEdgesInOrderWhenDue) {
  FakeClock clock;
  FakeGpioEdges fake(clock, 8);
  hal::GpioEdges& edges = fake;
  ASSERT_TRUE(fake.script_edge(100 * us, 3, true));
  ASSERT_TRUE(fake.script_edge(150 * us, 3, false));
  hal::GpioEdge e;
  EXPECT_EQ(edges.wait(e, 0), hal::IoStatus::timeout);
  EXPECT_EQ(edges.wait(e, 40 * us), hal::IoStatus::timeout);
  EXPECT_EQ(clock.now_ns(), 40 * us);
  ASSERT_EQ(edges.wait(e, 1000 * us), hal::IoStatus::ok);
  EXPECT_EQ(e.t_ns, 100 * us);
  EXPECT_EQ(e.seq, 0U);
  EXPECT_EQ(e.line, 3U);
  EXPECT_TRUE(e.rising);
  EXPECT_EQ(clock.now_ns(), 100 * us);
  ASSERT_EQ(edges.wait(e, 1000 * us), hal::IoStatus::ok);
  EXPECT_EQ(e.seq, 1U);
  EXPECT_FALSE(e.rising);
  EXPECT_EQ(edges.wait(e, 10 * us), hal::IoStatus::timeout);
  EXPECT_EQ(edges.stats().edges, 2U);
}

TEST(FakeGpioEdges, LostEdgesLeaveASeqGap) {
  FakeClock clock(1000 * us);
  FakeGpioEdges fake(clock, 8);
  for (int i = 0; i < 5; ++i) {
    ASSERT_TRUE(fake.script_edge(i * 10 * us, 0, i % 2 == 0));
  }
  fake.drop_next(2);
  hal::GpioEdge e;
  ASSERT_EQ(fake.wait(e, 0), hal::IoStatus::ok);
  EXPECT_EQ(e.seq, 2U);
  EXPECT_EQ(fake.stats().dropped, 2U);
}

TEST(FakeGpioEdges, FullScriptAndFaults) {
  FakeClock clock;
  FakeGpioEdges fake(clock, 1);
  EXPECT_TRUE(fake.script_edge(0, 0, true));
  EXPECT_FALSE(fake.script_edge(1, 0, false));
  hal::GpioEdge e;
  fake.fail_next_waits(1);
  EXPECT_EQ(fake.wait(e, 0), hal::IoStatus::io_error);
  fake.set_connected(false);
  EXPECT_EQ(fake.wait(e, 0), hal::IoStatus::no_device);
  fake.set_connected(true);
  ASSERT_EQ(fake.wait(e, 0), hal::IoStatus::ok);
  EXPECT_EQ(fake.stats().read_errors, 2U);
}

TEST(FakeGpioOutput, RecordsWritesWithTheirTime) {
  FakeClock clock(5 * us);
  FakeGpioOutput fake(clock, 2);
  hal::GpioOutput& out = fake;
  std::int64_t t = -1;
  ASSERT_EQ(out.set(true, &t), hal::IoStatus::ok);
  EXPECT_EQ(t, 5 * us);
  EXPECT_TRUE(fake.level());
  clock.advance_ns(10 * us);
  ASSERT_EQ(out.set(false, nullptr), hal::IoStatus::ok);
  ASSERT_EQ(out.set(true, nullptr), hal::IoStatus::ok);  // ring of 2 is full
  EXPECT_EQ(fake.writes_unrecorded(), 1U);
  FakeGpioWrite w;
  ASSERT_TRUE(fake.pop_write(w));
  EXPECT_EQ(w.t_ns, 5 * us);
  EXPECT_TRUE(w.level);
  ASSERT_TRUE(fake.pop_write(w));
  EXPECT_EQ(w.t_ns, 15 * us);
  EXPECT_FALSE(w.level);
  EXPECT_FALSE(fake.pop_write(w));
}

TEST(FakeGpioOutput, FaultsLeaveTheLevelAlone) {
  FakeClock clock;
  FakeGpioOutput fake(clock);
  std::int64_t t = -1;
  fake.fail_next_sets(1);
  EXPECT_EQ(fake.set(true, &t), hal::IoStatus::io_error);
  EXPECT_EQ(t, -1);
  EXPECT_FALSE(fake.level());
  fake.set_connected(false);
  EXPECT_EQ(fake.set(true, &t), hal::IoStatus::no_device);
  EXPECT_FALSE(fake.level());
  FakeGpioWrite w;
  EXPECT_FALSE(fake.pop_write(w));
}

TEST(FakeGpioOutput, LoopbackTurnsLevelChangesIntoEdges) {
  FakeClock clock(1000 * us);
  FakeGpioEdges strobe(clock);
  FakeGpioOutput trigger(clock, 16, FakeGpioLoopback{&strobe, 7, 20 * us});
  std::int64_t t_trigger = 0;
  ASSERT_EQ(trigger.set(true, &t_trigger), hal::IoStatus::ok);
  ASSERT_EQ(trigger.set(true, nullptr), hal::IoStatus::ok);  // no change, no edge
  clock.advance_ns(100 * us);
  ASSERT_EQ(trigger.set(false, nullptr), hal::IoStatus::ok);
  hal::GpioEdge e;
  ASSERT_EQ(strobe.wait(e, 1000 * us), hal::IoStatus::ok);
  EXPECT_EQ(e.t_ns, t_trigger + 20 * us);
  EXPECT_EQ(e.line, 7U);
  EXPECT_TRUE(e.rising);
  ASSERT_EQ(strobe.wait(e, 1000 * us), hal::IoStatus::ok);
  EXPECT_EQ(e.t_ns, 1120 * us);
  EXPECT_FALSE(e.rising);
  EXPECT_EQ(strobe.wait(e, 0), hal::IoStatus::timeout);
}

}  // namespace
}  // namespace vio::drivers
