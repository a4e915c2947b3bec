// SocketCanBus against a scripted kernel (FakeCanSocketOps): socket options, the transmit queue
// and its deadlines, down/recovery with back-off, receive timestamps, error frames, counters.
// Plus the real system calls on this host for the error message of a missing interface.
#include <gtest/gtest.h>
#include <linux/can/error.h>

#include <memory>
#include <stdexcept>
#include <string>

#include "socketcan_fake_ops.hpp"
#include "vio/drivers/socketcan/socketcan_bus.hpp"

namespace vio::drivers {
namespace {

using test::FakeCanSocketOps;
constexpr std::int64_t ms = 1'000'000;

hal::CanFrame frame(std::uint32_t id, std::uint8_t len = 2, bool fd = false) {
  hal::CanFrame f;
  f.id = id;
  f.len = len;
  f.fd = fd;
  f.data[0] = static_cast<std::uint8_t>(id);
  return f;
}

SocketCanConfig cfg(std::size_t queue = 4) {
  SocketCanConfig c;
  c.interface = "vcan0";
  c.tx_queue_capacity = queue;
  c.tx_deadline_ns = 20 * ms;
  c.reopen_backoff_min_ns = 10 * ms;
  c.reopen_backoff_max_ns = 80 * ms;
  return c;
}

class SocketCanBusTest : public ::testing::Test {
 protected:
  std::unique_ptr<FakeCanSocketOps> ops = std::make_unique<FakeCanSocketOps>();
};

TEST_F(SocketCanBusTest, OpensWithFiltersErrorMaskAndTimestamps) {
  SocketCanConfig c = cfg();
  c.fd = true;
  c.filters = {{0x100, 0x7F0, false}, {0x18FF0000, 0x1FFF0000, true}};
  ops->link.mtu = CANFD_MTU;
  SocketCanBus bus(c, *ops);
  EXPECT_EQ(ops->opens, 1);
  EXPECT_EQ(ops->last_params.ifindex, 3);
  EXPECT_TRUE(ops->last_params.fd_frames);
  EXPECT_TRUE(ops->last_params.timestamps);
  EXPECT_FALSE(ops->last_params.receive_own);
  EXPECT_EQ(ops->last_params.error_mask, CAN_ERR_MASK);
  ASSERT_EQ(ops->last_params.filter_count, 2U);
  EXPECT_EQ(ops->last_filters[0].can_id, 0x100U);
  EXPECT_EQ(ops->last_filters[0].can_mask, 0x7F0U | CAN_EFF_FLAG | CAN_RTR_FLAG);
  EXPECT_EQ(ops->last_filters[1].can_id, 0x18FF0000U | CAN_EFF_FLAG);
  EXPECT_EQ(bus.error_state(), hal::CanErrorState::active);
}

TEST_F(SocketCanBusTest, NoFiltersKeepsTheKernelDefault) {
  SocketCanConfig c = cfg();
  c.error_frames = false;
  SocketCanBus bus(c, *ops);
  EXPECT_EQ(ops->last_params.filters, nullptr);
  EXPECT_EQ(ops->last_params.error_mask, 0U);
}

TEST_F(SocketCanBusTest, MissingInterfaceNamesItAndTheErrno) {
  ops->index_result = -ENODEV;
  SocketCanConfig c = cfg();
  c.interface = "vcan9";
  try {
    SocketCanBus bus(c, *ops);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "CAN interface 'vcan9' not found (ENODEV)");
  }
}

TEST(SocketCanBusHost, MissingInterfaceWithTheRealSystemCalls) {
  SocketCanConfig c;
  c.interface = "vcan9";
  try {
    SocketCanBus bus(c);
    FAIL() << "vcan9 exists on this machine?";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "CAN interface 'vcan9' not found (ENODEV)");
  }
}

TEST_F(SocketCanBusTest, NotACanInterface) {
  ops->open_result = {-1, ENODEV, "bind"};
  SocketCanConfig c = cfg();
  c.interface = "lo";
  EXPECT_THROW(
      {
        try {
          SocketCanBus bus(c, *ops);
        } catch (const std::runtime_error& e) {
          EXPECT_STREQ(e.what(), "'lo' is not a CAN interface (bind: ENODEV)");
          throw;
        }
      },
      std::runtime_error);
}

TEST_F(SocketCanBusTest, KernelWithoutCanSaysSo) {
  ops->open_result = {-1, EAFNOSUPPORT, "socket(PF_CAN, SOCK_RAW, CAN_RAW)"};
  try {
    SocketCanBus bus(cfg(), *ops);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("EAFNOSUPPORT; modprobe can-raw"), std::string::npos) << e.what();
  }
}

TEST_F(SocketCanBusTest, FdOnAClassicInterfaceIsRefused) {
  SocketCanConfig c = cfg();
  c.fd = true;
  try {
    SocketCanBus bus(c, *ops);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "CAN interface 'vcan0' has MTU 16: not CAN FD capable (ip link set vcan0 mtu 72)");
  }
}

TEST_F(SocketCanBusTest, BadConfigurations) {
  SocketCanConfig c = cfg();
  c.interface = "";
  EXPECT_THROW(SocketCanBus(c, *ops), std::invalid_argument);
  c.interface = "sixteen-chars-xx";
  EXPECT_THROW(SocketCanBus(c, *ops), std::invalid_argument);
  c.interface = "vcan 0";
  EXPECT_THROW(SocketCanBus(c, *ops), std::invalid_argument);
  c = cfg();
  c.filters = {{0x800, 0x7FF, false}};
  EXPECT_THROW(SocketCanBus(c, *ops), std::invalid_argument);
  c = cfg();
  c.filters.resize(CAN_RAW_FILTER_MAX + 1U);
  EXPECT_THROW(SocketCanBus(c, *ops), std::invalid_argument);
  c = cfg();
  c.tx_deadline_ns = 0;
  EXPECT_THROW(SocketCanBus(c, *ops), std::invalid_argument);
  EXPECT_EQ(ops->opens, 0);
}

TEST_F(SocketCanBusTest, SendWritesTheKernelFrame) {
  SocketCanBus bus(cfg(), *ops);
  hal::CanFrame f = frame(0x1234567, 3);
  f.extended = true;
  ASSERT_EQ(bus.send(f), hal::IoStatus::ok);
  ASSERT_EQ(ops->sent_count, 1U);
  EXPECT_EQ(ops->sent_size[0], CAN_MTU);
  EXPECT_EQ(ops->sent[0].can_id, 0x1234567U | CAN_EFF_FLAG);
  EXPECT_EQ(ops->sent[0].len, 3U);
  EXPECT_EQ(bus.stats().tx_frames, 1U);
}

TEST_F(SocketCanBusTest, InvalidAndUnsupportedFrames) {
  SocketCanBus bus(cfg(), *ops);
  EXPECT_EQ(bus.send(frame(0x800)), hal::IoStatus::bad_data);
  EXPECT_EQ(bus.send(frame(0x10, 12, true)), hal::IoStatus::unsupported) << "FD on a classic bus";
  EXPECT_EQ(bus.stats().bad_frames, 2U);
  EXPECT_EQ(ops->send_calls, 0U);
}

TEST_F(SocketCanBusTest, FullKernelQueueQueuesAndRetriesInOrder) {
  SocketCanBus bus(cfg(), *ops);
  ops->script_send(-EAGAIN);  // A refused
  ASSERT_EQ(bus.send(frame(0xA)), hal::IoStatus::ok);
  EXPECT_EQ(bus.tx_pending(), 1U);
  ops->script_send(-ENOBUFS);  // A refused again on the retry before B: B queues behind A
  ASSERT_EQ(bus.send(frame(0xB)), hal::IoStatus::ok);
  EXPECT_EQ(bus.tx_pending(), 2U);
  EXPECT_EQ(ops->sent_count, 0U);
  ASSERT_EQ(bus.send(frame(0xC)), hal::IoStatus::ok);  // kernel has room: A, B, then C
  EXPECT_EQ(bus.tx_pending(), 0U);
  ASSERT_EQ(ops->sent_count, 3U);
  EXPECT_EQ(ops->sent[0].can_id, 0xAU);
  EXPECT_EQ(ops->sent[1].can_id, 0xBU);
  EXPECT_EQ(ops->sent[2].can_id, 0xCU);
  const SocketCanStats s = bus.detailed_stats();
  EXPECT_EQ(s.hal.tx_frames, 3U);
  EXPECT_EQ(s.tx_kernel_busy, 2U);
  EXPECT_EQ(s.tx_queued, 2U);
  EXPECT_EQ(s.tx_sent_from_queue, 2U);
  EXPECT_EQ(s.tx_dropped_stale, 0U);
}

TEST_F(SocketCanBusTest, StaleQueuedFramesAreDroppedAndCounted) {
  SocketCanBus bus(cfg(), *ops);
  ops->script_send(-ENOBUFS);  // A refused
  ops->script_send(-ENOBUFS);  // A's retry before B refused: B queues behind A
  ASSERT_EQ(bus.send(frame(0xA)), hal::IoStatus::ok);  // deadline now + 20 ms
  ASSERT_EQ(bus.send_before(frame(0xB), ops->mono_ns + 100 * ms), hal::IoStatus::ok);  // behind A
  ops->mono_ns += 30 * ms;
  EXPECT_EQ(bus.poll_tx(), 0U);  // A stale: dropped; B still in time: written
  ASSERT_EQ(ops->sent_count, 1U);
  EXPECT_EQ(ops->sent[0].can_id, 0xBU);
  const SocketCanStats s = bus.detailed_stats();
  EXPECT_EQ(s.tx_dropped_stale, 1U);
  EXPECT_EQ(s.hal.tx_errors, 1U);
  EXPECT_EQ(s.tx_sent_from_queue, 1U);
}

TEST_F(SocketCanBusTest, FullUserQueueIsWouldBlock) {
  SocketCanBus bus(cfg(2), *ops);
  for (int i = 0; i < 10; ++i) {
    ops->script_send(-EAGAIN);
  }
  EXPECT_EQ(bus.send(frame(1)), hal::IoStatus::ok);
  EXPECT_EQ(bus.send(frame(2)), hal::IoStatus::ok);
  EXPECT_EQ(bus.send(frame(3)), hal::IoStatus::would_block);
  EXPECT_EQ(bus.tx_pending(), 2U);
  const hal::CanStats s = bus.stats();
  EXPECT_EQ(s.tx_queue_full, 1U);
  EXPECT_EQ(s.tx_frames, 2U);
}

TEST_F(SocketCanBusTest, ZeroCapacityQueueRefusesAtOnce) {
  SocketCanBus bus(cfg(0), *ops);
  ops->script_send(-ENOBUFS);
  EXPECT_EQ(bus.send(frame(1)), hal::IoStatus::would_block);
  EXPECT_EQ(bus.send(frame(2)), hal::IoStatus::ok);
}

TEST_F(SocketCanBusTest, DownThenBackoffThenRecovery) {
  SocketCanBus bus(cfg(), *ops);
  ops->script_send(-ENETDOWN);
  EXPECT_EQ(bus.send(frame(1)), hal::IoStatus::no_device);
  EXPECT_EQ(bus.error_state(), hal::CanErrorState::down);
  ops->link.up = false;
  const std::size_t calls = ops->send_calls;
  const int probes = ops->probes;
  EXPECT_EQ(bus.send(frame(2)), hal::IoStatus::no_device);
  EXPECT_EQ(ops->send_calls, calls) << "no write while down";
  EXPECT_EQ(ops->probes, probes) << "no probe before the back-off";
  ops->mono_ns += 10 * ms;  // first probe: still down -> back-off doubles to 20 ms
  EXPECT_EQ(bus.send(frame(3)), hal::IoStatus::no_device);
  EXPECT_EQ(ops->probes, probes + 1);
  ops->mono_ns += 15 * ms;
  EXPECT_EQ(bus.send(frame(4)), hal::IoStatus::no_device);
  EXPECT_EQ(ops->probes, probes + 1) << "15 ms < 20 ms back-off";
  ops->link.up = true;
  ops->mono_ns += 5 * ms;
  EXPECT_EQ(bus.send(frame(5)), hal::IoStatus::ok);
  EXPECT_EQ(bus.error_state(), hal::CanErrorState::active);
  EXPECT_EQ(ops->opens, 2);
  EXPECT_EQ(ops->replaces, 1);
  EXPECT_EQ(ops->last_replace_target, 7) << "the descriptor number stays";
  const SocketCanStats s = bus.detailed_stats();
  EXPECT_EQ(s.down_events, 1U);
  EXPECT_EQ(s.reopens, 1U);
  EXPECT_EQ(s.reopen_failures, 1U);
  EXPECT_EQ(s.link_probes, 2U);
  EXPECT_EQ(s.tx_dropped_down, 4U);
  EXPECT_EQ(s.hal.tx_errors, 4U);
  EXPECT_EQ(s.hal.tx_frames, 1U);
}

TEST_F(SocketCanBusTest, BackoffIsCappedAtTheMaximum) {
  SocketCanBus bus(cfg(), *ops);
  ops->script_send(-ENXIO);
  ASSERT_EQ(bus.send(frame(1)), hal::IoStatus::no_device);
  ops->index_result = -ENODEV;  // interface gone entirely
  int probes = 0;
  for (int i = 0; i < 400; ++i) {  // 400 ms in 1 ms steps; back-off 10,20,40,80,80,...
    ops->mono_ns += ms;
    const int before = ops->probes;
    (void)bus.poll_tx();
    probes += ops->probes - before;
  }
  EXPECT_GE(probes, 5);
  EXPECT_LE(probes, 7);
  EXPECT_EQ(bus.error_state(), hal::CanErrorState::down);
}

TEST_F(SocketCanBusTest, InterfaceDownAtConstructionStartsDown) {
  ops->link.up = false;
  SocketCanBus bus(cfg(), *ops);
  EXPECT_EQ(bus.error_state(), hal::CanErrorState::down);
  EXPECT_EQ(bus.send(frame(1)), hal::IoStatus::no_device);
}

TEST_F(SocketCanBusTest, ReceiveMapsTheKernelStampToMonotonic) {
  SocketCanBus bus(cfg(), *ops);
  const std::int64_t t_rx = ops->mono_ns + 3 * ms;
  ops->script_rx(FakeCanSocketOps::data_frame(0x321, 4, t_rx + 2 * ms,
                                              t_rx + FakeCanSocketOps::realtime_offset_ns));
  hal::CanFrame out;
  ASSERT_EQ(bus.receive(out, 10 * ms), hal::IoStatus::ok);
  EXPECT_EQ(out.id, 0x321U);
  EXPECT_EQ(out.len, 4U);
  EXPECT_EQ(out.data[3], 0xA3U);
  EXPECT_EQ(out.t_ns, t_rx) << "the kernel's stamp, not the read time 2 ms later";
  EXPECT_EQ(bus.stats().rx_frames, 1U);
}

TEST_F(SocketCanBusTest, FrameWithoutStampGetsTheReadTime) {
  SocketCanBus bus(cfg(), *ops);
  ops->script_rx(FakeCanSocketOps::data_frame(0x1, 1, ops->mono_ns));
  hal::CanFrame out;
  ASSERT_EQ(bus.receive(out, 0), hal::IoStatus::ok);
  EXPECT_EQ(out.t_ns, ops->mono_ns);
  EXPECT_EQ(bus.detailed_stats().rx_timestamp_missing, 1U);
}

TEST_F(SocketCanBusTest, ReceiveTimesOut) {
  SocketCanBus bus(cfg(), *ops);
  const std::int64_t t0 = ops->mono_ns;
  hal::CanFrame out;
  EXPECT_EQ(bus.receive(out, 0), hal::IoStatus::timeout);
  EXPECT_EQ(ops->mono_ns, t0);
  EXPECT_EQ(bus.receive(out, 5 * ms), hal::IoStatus::timeout);
  EXPECT_EQ(ops->mono_ns, t0 + 5 * ms);
  ops->script_rx(FakeCanSocketOps::data_frame(0x2, 1, t0 + 20 * ms));  // beyond the next timeout
  EXPECT_EQ(bus.receive(out, 5 * ms), hal::IoStatus::timeout);
  EXPECT_EQ(bus.receive(out, 50 * ms), hal::IoStatus::ok);
  EXPECT_EQ(out.id, 0x2U);
}

TEST_F(SocketCanBusTest, MalformedFramesAreSkippedAndCounted) {
  SocketCanConfig c = cfg();
  c.fd = true;
  ops->link.mtu = CANFD_MTU;
  SocketCanBus bus(c, *ops);
  ops->script_rx(FakeCanSocketOps::data_frame(0x10, 13, 0, -1, true));  // FD length 13
  ops->script_rx(FakeCanSocketOps::data_frame(0x11 | CAN_RTR_FLAG, 0, 0));
  ops->script_rx(FakeCanSocketOps::data_frame(0x12, 24, 0, -1, true));
  hal::CanFrame out;
  ASSERT_EQ(bus.receive(out, 0), hal::IoStatus::ok);
  EXPECT_EQ(out.id, 0x12U);
  EXPECT_TRUE(out.fd);
  EXPECT_EQ(out.len, 24U);
  EXPECT_EQ(bus.stats().bad_frames, 2U);
}

FakeCanSocketOps::Rx error_rx(canid_t cls, std::uint8_t d1 = 0) {
  FakeCanSocketOps::Rx r;
  r.frame.can_id = CAN_ERR_FLAG | cls;
  r.frame.len = CAN_ERR_DLC;
  r.frame.data[1] = d1;
  return r;
}

TEST_F(SocketCanBusTest, ErrorFramesDriveTheState) {
  SocketCanBus bus(cfg(), *ops);
  ops->script_rx(error_rx(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_PASSIVE));
  ops->script_rx(FakeCanSocketOps::data_frame(0x5, 1, 0));
  hal::CanFrame out;
  ASSERT_EQ(bus.receive(out, 0), hal::IoStatus::ok) << "error frames are consumed, data returned";
  EXPECT_EQ(out.id, 0x5U);
  EXPECT_EQ(bus.error_state(), hal::CanErrorState::passive);
  EXPECT_EQ(bus.send(frame(1)), hal::IoStatus::ok) << "passive still sends";

  ops->script_rx(error_rx(CAN_ERR_BUSOFF));
  EXPECT_EQ(bus.receive(out, 0), hal::IoStatus::io_error);
  EXPECT_EQ(bus.error_state(), hal::CanErrorState::bus_off);
  EXPECT_EQ(bus.send(frame(2)), hal::IoStatus::io_error) << "before any probe";
  EXPECT_EQ(bus.receive(out, 0), hal::IoStatus::io_error) << "timeout while bus-off";

  ops->script_rx(error_rx(CAN_ERR_RESTARTED));
  EXPECT_EQ(bus.receive(out, 0), hal::IoStatus::timeout);
  EXPECT_EQ(bus.error_state(), hal::CanErrorState::active);
  const SocketCanStats s = bus.detailed_stats();
  EXPECT_EQ(s.error_frames, 3U);
  EXPECT_EQ(s.hal.rx_errors, 2U);
  EXPECT_EQ(s.hal.tx_errors, 1U);
}

TEST_F(SocketCanBusTest, BusOffRecoversWhenTheCarrierReturns) {
  SocketCanBus bus(cfg(), *ops);
  ops->script_rx(error_rx(CAN_ERR_BUSOFF));
  hal::CanFrame out;
  ASSERT_EQ(bus.receive(out, 0), hal::IoStatus::io_error);
  ops->link.running = false;  // the controller driver dropped the carrier
  ops->mono_ns += 10 * ms;
  EXPECT_EQ(bus.send(frame(1)), hal::IoStatus::io_error);
  ops->link.running = true;  // restart-ms brought it back
  ops->mono_ns += 20 * ms;
  EXPECT_EQ(bus.send(frame(2)), hal::IoStatus::ok);
  EXPECT_EQ(bus.error_state(), hal::CanErrorState::active);
  EXPECT_EQ(ops->opens, 1) << "bus-off needs no new socket";
}

TEST_F(SocketCanBusTest, ControllerOverflowAndSocketDropsAreOverruns) {
  SocketCanBus bus(cfg(), *ops);
  ops->script_rx(error_rx(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_OVERFLOW));
  auto a = FakeCanSocketOps::data_frame(0x1, 1, 0);
  a.meta.has_drop_count = true;
  a.meta.drop_count = 0;
  auto b = a;
  b.meta.drop_count = 5;  // the socket lost five frames between a and b
  ops->script_rx(a);
  ops->script_rx(b);
  hal::CanFrame out;
  ASSERT_EQ(bus.receive(out, 0), hal::IoStatus::ok);
  ASSERT_EQ(bus.receive(out, 0), hal::IoStatus::ok);
  const SocketCanStats s = bus.detailed_stats();
  EXPECT_EQ(s.hal.rx_overruns, 6U);
  EXPECT_EQ(s.controller_rx_overflows, 1U);
}

TEST_F(SocketCanBusTest, ReceiveSeesTheInterfaceGoDownAndWaitsForIt) {
  SocketCanBus bus(cfg(), *ops);
  FakeCanSocketOps::Rx down;
  down.error = -ENETDOWN;
  ops->script_rx(down);
  hal::CanFrame out;
  EXPECT_EQ(bus.receive(out, 5 * ms), hal::IoStatus::no_device);
  EXPECT_EQ(bus.error_state(), hal::CanErrorState::down);
  ops->link.up = false;
  const std::int64_t t0 = ops->mono_ns;
  EXPECT_EQ(bus.receive(out, 50 * ms), hal::IoStatus::no_device);
  EXPECT_EQ(ops->mono_ns, t0 + 50 * ms) << "waits out the timeout instead of spinning";
  ops->link.up = true;
  ops->script_rx(FakeCanSocketOps::data_frame(0x9, 1, ops->mono_ns + 30 * ms));
  EXPECT_EQ(bus.receive(out, 200 * ms), hal::IoStatus::ok) << "recovers within the call";
  EXPECT_EQ(out.id, 0x9U);
  EXPECT_EQ(bus.error_state(), hal::CanErrorState::active);
  EXPECT_EQ(bus.detailed_stats().reopens, 1U);
}

}  // namespace
}  // namespace vio::drivers
