// SocketCanBus allocates nothing per frame after construction: send (direct, queued, stale, down,
// recovery) and receive (data, error frames, timeouts) on a scripted kernel, and the real system
// calls on their error paths on this host (no CAN here).
#include <gtest/gtest.h>
#include <linux/can/error.h>

#include <memory>

#include "socketcan_fake_ops.hpp"
#include "vio/drivers/socketcan/socketcan_bus.hpp"
#include "vio/rt/alloc_guard.hpp"

namespace vio::drivers {
namespace {

constexpr std::int64_t ms = 1'000'000;

TEST(SocketCanAllocations, ReplacementOperatorNewIsActive) {
  ASSERT_TRUE(rt::alloc_guard::replacement_active());
}

TEST(SocketCanAllocations, SendAndReceivePathsAllocateNothing) {
  auto ops = std::make_unique<test::FakeCanSocketOps>();
  SocketCanConfig c;
  c.interface = "vcan0";
  c.filters = {{0x100, 0x700, false}};
  c.tx_queue_capacity = 8;
  SocketCanBus bus(c, *ops);
  hal::CanFrame f;
  f.id = 0x123;
  f.len = 8;
  hal::CanFrame out;
  std::size_t ok = 0;
  rt::AllocGuard guard;
  for (int i = 0; i < 500; ++i) {
    if (i % 5 == 0) {
      ops->script_send(-ENOBUFS);
    }
    if (i % 97 == 0) {
      ops->script_send(-ENETDOWN);
    }
    ok += bus.send(f) == hal::IoStatus::ok ? 1U : 0U;
    ops->mono_ns += ms;
    (void)bus.poll_tx();
    auto rx = test::FakeCanSocketOps::data_frame(0x101, 4, ops->mono_ns, ops->realtime_ns());
    rx.meta.has_drop_count = true;
    rx.meta.drop_count = static_cast<std::uint32_t>(i / 50);
    ops->script_rx(rx);
    if (i % 31 == 0) {
      test::FakeCanSocketOps::Rx e;
      e.frame.can_id = CAN_ERR_FLAG | CAN_ERR_CRTL;
      e.frame.len = CAN_ERR_DLC;
      e.frame.data[1] = CAN_ERR_CRTL_RX_WARNING;
      ops->script_rx(e);
    }
    (void)bus.receive(out, 2 * ms);
    (void)bus.receive(out, 0);
    ops->mono_ns += 20 * ms;  // lets queued frames go stale and the back-off expire
  }
  (void)bus.stats();
  (void)bus.detailed_stats();
  EXPECT_EQ(guard.allocations(), 0U);
  EXPECT_GT(ok, 400U);
  const SocketCanStats s = bus.detailed_stats();
  EXPECT_GT(s.tx_queued, 0U) << "the queued path was exercised";
  EXPECT_GT(s.reopens, 0U) << "the recovery path was exercised";
  EXPECT_GT(s.error_frames, 0U);
  EXPECT_GT(s.hal.rx_frames, 400U);
}

TEST(SocketCanAllocations, RealSystemCallErrorPathsAllocateNothing) {
  LinuxCanSocketOps& ops = LinuxCanSocketOps::instance();
  canfd_frame k{};
  CanRxMeta meta;
  CanLinkInfo link;
  rt::AllocGuard guard;
  EXPECT_EQ(ops.send(-1, &k, CAN_MTU), -EBADF);
  EXPECT_EQ(ops.receive(-1, &k, sizeof k, meta), -EBADF);
  EXPECT_EQ(ops.interface_index("vcan9"), -ENODEV);
  EXPECT_EQ(ops.link_info("vcan9", link), -ENODEV);
  EXPECT_EQ(ops.link_info("lo", link), 0);
  EXPECT_GE(ops.wait_readable(-1, 0), 0);  // poll ignores negative descriptors
  (void)ops.monotonic_ns();
  (void)ops.realtime_ns();
  EXPECT_EQ(guard.allocations(), 0U);
  EXPECT_TRUE(link.up);
}

}  // namespace
}  // namespace vio::drivers
