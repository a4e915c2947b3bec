// FakeCanBus honours the hal::CanBus contract: frame validation, never-blocking send with a
// bounded queue, bus states, timed receive of scripted frames, and its counters.
#include <gtest/gtest.h>

#include "vio/drivers/fake_can_bus.hpp"
#include "vio/drivers/fake_clock.hpp"

namespace vio::drivers {
namespace {

constexpr std::int64_t ms = 1'000'000;

hal::CanFrame frame(std::uint32_t id, std::uint8_t len, bool fd = false, std::int64_t t_ns = 0) {
  hal::CanFrame f;
  f.id = id;
  f.len = len;
  f.fd = fd;
  f.t_ns = t_ns;
  for (std::uint8_t i = 0; i < len; ++i) {
    f.data[i] = static_cast<std::uint8_t>(id + i);
  }
  return f;
}

TEST(FakeCanBus, RecordsSentFramesWithTheClockTime) {
  FakeClock clock(7 * ms);
  FakeCanBus fake(clock);
  hal::CanBus& bus = fake;
  ASSERT_EQ(bus.send(frame(0x123, 8)), hal::IoStatus::ok);
  auto fd = frame(0x1ABCDEF, 64, true);
  fd.extended = true;
  fd.brs = true;
  ASSERT_EQ(bus.send(fd), hal::IoStatus::ok);
  EXPECT_EQ(fake.sent_pending(), 2U);
  hal::CanFrame out;
  ASSERT_TRUE(fake.pop_sent(out));
  EXPECT_EQ(out.id, 0x123U);
  EXPECT_EQ(out.len, 8);
  EXPECT_EQ(out.data[7], static_cast<std::uint8_t>(0x123 + 7));
  EXPECT_EQ(out.t_ns, 7 * ms);
  ASSERT_TRUE(fake.pop_sent(out));
  EXPECT_TRUE(out.fd && out.brs && out.extended);
  EXPECT_EQ(out.len, 64);
  EXPECT_EQ(out.data[63], static_cast<std::uint8_t>(0x1ABCDEF + 63));
  EXPECT_FALSE(fake.pop_sent(out));
  EXPECT_EQ(bus.stats().tx_frames, 2U);
}

TEST(FakeCanBus, InvalidFramesAreBadData) {
  FakeClock clock;
  FakeCanBus fake(clock);
  hal::CanBus& bus = fake;
  EXPECT_EQ(bus.send(frame(0x123, 9)), hal::IoStatus::bad_data) << "classic len 9";
  EXPECT_EQ(bus.send(frame(0x123, 13, true)), hal::IoStatus::bad_data) << "FD len 13";
  EXPECT_EQ(bus.send(frame(0x800, 1)), hal::IoStatus::bad_data) << "11-bit id overflow";
  auto brs = frame(0x10, 2);
  brs.brs = true;
  EXPECT_EQ(bus.send(brs), hal::IoStatus::bad_data) << "BRS on a classic frame";
  EXPECT_EQ(bus.stats().bad_frames, 4U);
  EXPECT_EQ(bus.stats().tx_frames, 0U);
  EXPECT_EQ(fake.sent_pending(), 0U);
}

TEST(FakeCanBus, FullQueueWouldBlock) {
  FakeClock clock;
  FakeCanBus fake(clock, 2, 4);
  hal::CanBus& bus = fake;
  EXPECT_EQ(bus.send(frame(1, 1)), hal::IoStatus::ok);
  EXPECT_EQ(bus.send(frame(2, 1)), hal::IoStatus::ok);
  EXPECT_EQ(bus.send(frame(3, 1)), hal::IoStatus::would_block);
  hal::CanFrame out;
  ASSERT_TRUE(fake.pop_sent(out));
  EXPECT_EQ(bus.send(frame(3, 1)), hal::IoStatus::ok);
  fake.set_tx_queue_full(true);
  ASSERT_TRUE(fake.pop_sent(out));
  EXPECT_EQ(bus.send(frame(4, 1)), hal::IoStatus::would_block) << "forced full";
  fake.set_tx_queue_full(false);
  EXPECT_EQ(bus.send(frame(4, 1)), hal::IoStatus::ok);
  const auto s = bus.stats();
  EXPECT_EQ(s.tx_queue_full, 2U);
  EXPECT_EQ(s.tx_frames, 4U);
}

TEST(FakeCanBus, BusStatesGateSendAndReceive) {
  FakeClock clock;
  FakeCanBus fake(clock);
  hal::CanBus& bus = fake;
  hal::CanFrame out;
  EXPECT_EQ(bus.error_state(), hal::CanErrorState::active);
  for (auto st : {hal::CanErrorState::warning, hal::CanErrorState::passive}) {
    fake.set_error_state(st);
    EXPECT_EQ(bus.error_state(), st);
    EXPECT_EQ(bus.send(frame(1, 1)), hal::IoStatus::ok) << to_string(st);
  }
  fake.set_error_state(hal::CanErrorState::bus_off);
  EXPECT_EQ(bus.send(frame(1, 1)), hal::IoStatus::io_error);
  EXPECT_EQ(bus.receive(out, 0), hal::IoStatus::io_error);
  fake.set_error_state(hal::CanErrorState::down);
  EXPECT_EQ(bus.send(frame(1, 1)), hal::IoStatus::no_device);
  EXPECT_EQ(bus.receive(out, 0), hal::IoStatus::no_device);
  fake.set_error_state(hal::CanErrorState::active);
  EXPECT_EQ(bus.send(frame(1, 1)), hal::IoStatus::ok);
  const auto s = bus.stats();
  EXPECT_EQ(s.tx_errors, 2U);
  EXPECT_EQ(s.rx_errors, 2U);
  EXPECT_EQ(s.tx_frames, 3U);
}

TEST(FakeCanBus, ReceiveDeliversScriptedFramesWhenDue) {
  FakeClock clock;
  FakeCanBus fake(clock);
  hal::CanBus& bus = fake;
  hal::CanFrame out;
  EXPECT_EQ(bus.receive(out, 3 * ms), hal::IoStatus::timeout) << "nothing scripted";
  EXPECT_EQ(clock.now_ns(), 3 * ms);
  ASSERT_TRUE(fake.script_receive(frame(0x10, 2, false, 10 * ms)));
  ASSERT_TRUE(fake.script_receive(frame(0x20, 3, false, 12 * ms)));
  EXPECT_EQ(bus.receive(out, 0), hal::IoStatus::timeout);
  EXPECT_EQ(bus.receive(out, 2 * ms), hal::IoStatus::timeout);
  EXPECT_EQ(clock.now_ns(), 5 * ms);
  ASSERT_EQ(bus.receive(out, 100 * ms), hal::IoStatus::ok);
  EXPECT_EQ(out.id, 0x10U);
  EXPECT_EQ(out.t_ns, 10 * ms);
  EXPECT_EQ(clock.now_ns(), 10 * ms);
  clock.set_ns(20 * ms);
  ASSERT_EQ(bus.receive(out, 0), hal::IoStatus::ok);
  EXPECT_EQ(out.id, 0x20U);
  EXPECT_EQ(out.len, 3);
  EXPECT_EQ(out.data[2], 0x22);
  EXPECT_EQ(bus.stats().rx_frames, 2U);
}

TEST(FakeCanBus, MalformedScriptedFramesAreSkippedAndCounted) {
  FakeClock clock(50 * ms);
  FakeCanBus fake(clock);
  ASSERT_TRUE(fake.script_receive(frame(0x10, 9, false, 1 * ms)));  // classic len 9
  ASSERT_TRUE(fake.script_receive(frame(0x11, 1, false, 2 * ms)));
  hal::CanFrame out;
  ASSERT_EQ(fake.receive(out, 0), hal::IoStatus::ok);
  EXPECT_EQ(out.id, 0x11U);
  EXPECT_EQ(fake.stats().bad_frames, 1U);
}

TEST(FakeCanBus, FullReceiveScriptCountsOverruns) {
  FakeClock clock;
  FakeCanBus fake(clock, 4, 2);
  EXPECT_TRUE(fake.script_receive(frame(1, 0)));
  EXPECT_TRUE(fake.script_receive(frame(2, 0)));
  EXPECT_FALSE(fake.script_receive(frame(3, 0)));
  EXPECT_EQ(fake.stats().rx_overruns, 1U);
}

}  // namespace
}  // namespace vio::drivers
