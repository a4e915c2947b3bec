// hal::CanFrame <-> struct can_frame / canfd_frame, and SocketCAN error-frame decoding, and the
// recvmsg() control-message parser: everything of the driver that needs no CAN interface.
#include <gtest/gtest.h>
#include <linux/can/error.h>
#include <linux/net_tstamp.h>

#include <cstring>
#include <ctime>

#include "vio/drivers/socketcan/can_error_frame.hpp"
#include "vio/drivers/socketcan/can_socket_ops.hpp"
#include "vio/drivers/socketcan/socketcan_frame.hpp"

namespace vio::drivers {
namespace {

hal::CanFrame make(std::uint32_t id, std::uint8_t len, bool ext = false, bool fd = false, bool brs = false) {
  hal::CanFrame f;
  f.id = id;
  f.len = len;
  f.extended = ext;
  f.fd = fd;
  f.brs = brs;
  for (std::uint8_t i = 0; i < len; ++i) {
    f.data[i] = static_cast<std::uint8_t>(3U * i + 1U);
  }
  return f;
}

TEST(SocketCanFrame, ClassicStandardToKernel) {
  const auto k = to_kernel_frame(make(0x123, 8));
  ASSERT_TRUE(k);
  EXPECT_EQ(k->size, CAN_MTU);
  EXPECT_EQ(k->frame.can_id, 0x123U);
  EXPECT_EQ(k->frame.len, 8U);
  EXPECT_EQ(k->frame.flags, 0U);
  EXPECT_EQ(k->frame.data[0], 1U);
  EXPECT_EQ(k->frame.data[7], 22U);
  can_frame c{};
  std::memcpy(&c, &k->frame, sizeof c);  // the classic struct reads the same bytes
  EXPECT_EQ(c.can_dlc, 8U);
  EXPECT_EQ(c.data[7], 22U);
}

TEST(SocketCanFrame, ExtendedIdCarriesEffFlag) {
  const auto k = to_kernel_frame(make(0x1ABCDEF0, 3, true));
  ASSERT_TRUE(k);
  EXPECT_EQ(k->frame.can_id, 0x1ABCDEF0U | CAN_EFF_FLAG);
  EXPECT_EQ(k->size, CAN_MTU);
}

TEST(SocketCanFrame, FdWithBrsToKernel) {
  const auto k = to_kernel_frame(make(0x310, 64, false, true, true));
  ASSERT_TRUE(k);
  EXPECT_EQ(k->size, CANFD_MTU);
  EXPECT_EQ(k->frame.len, 64U);
  EXPECT_EQ(k->frame.flags & CANFD_BRS, CANFD_BRS);
  EXPECT_EQ(k->frame.data[63], static_cast<std::uint8_t>(3U * 63U + 1U));
  const auto no_brs = to_kernel_frame(make(0x310, 12, false, true, false));
  ASSERT_TRUE(no_brs);
  EXPECT_EQ(no_brs->frame.flags & CANFD_BRS, 0U);
}

TEST(SocketCanFrame, InvalidFramesAreRefused) {
  EXPECT_FALSE(to_kernel_frame(make(0x800, 1)));              // 12-bit id without extended
  EXPECT_FALSE(to_kernel_frame(make(0x20000000, 1, true)));   // 30-bit id
  EXPECT_FALSE(to_kernel_frame(make(0x10, 9)));               // classic carries at most 8
  EXPECT_FALSE(to_kernel_frame(make(0x10, 13, false, true)));  // 13 is no FD length
  EXPECT_FALSE(to_kernel_frame(make(0x10, 8, false, false, true)));  // BRS without FD
}

TEST(SocketCanFrame, EveryValidLengthRoundTrips) {
  for (int fd = 0; fd < 2; ++fd) {
    for (std::uint8_t dlc = 0; dlc < 16; ++dlc) {
      const std::uint8_t len = hal::can_dlc_to_len(dlc, fd != 0);
      if (fd == 0 && dlc > 8) {
        continue;
      }
      const hal::CanFrame in = make(0x7FF, len, false, fd != 0, fd != 0 && dlc % 2 == 0);
      const auto k = to_kernel_frame(in);
      ASSERT_TRUE(k) << "len " << int{len};
      const auto out = from_kernel_frame(k->frame, k->size);
      ASSERT_TRUE(out) << "len " << int{len};
      EXPECT_EQ(out->id, in.id);
      EXPECT_EQ(out->len, in.len);
      EXPECT_EQ(out->fd, in.fd);
      EXPECT_EQ(out->brs, in.brs);
      EXPECT_EQ(out->extended, in.extended);
      EXPECT_EQ(0, std::memcmp(out->data.data(), in.data.data(), in.len));
    }
  }
}

TEST(SocketCanFrame, ReceivedExtendedClassic) {
  canfd_frame k{};
  k.can_id = 0x00000001U | CAN_EFF_FLAG;  // id 1, but 29-bit
  k.len = 2;
  k.data[0] = 0xDE;
  k.data[1] = 0xAD;
  const auto f = from_kernel_frame(k, CAN_MTU);
  ASSERT_TRUE(f);
  EXPECT_TRUE(f->extended);
  EXPECT_FALSE(f->fd);
  EXPECT_EQ(f->id, 1U);
  EXPECT_EQ(f->data[1], 0xADU);
}

TEST(SocketCanFrame, ReceivedFramesTheHalCannotCarryAreRejected) {
  canfd_frame k{};
  k.can_id = 0x123U | CAN_RTR_FLAG;
  EXPECT_FALSE(from_kernel_frame(k, CAN_MTU)) << "remote frame";
  k.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF;
  k.len = CAN_ERR_DLC;
  EXPECT_FALSE(from_kernel_frame(k, CAN_MTU)) << "error frame";
  k.can_id = 0x123;
  k.len = 13;
  EXPECT_FALSE(from_kernel_frame(k, CANFD_MTU)) << "FD length 13";
  k.len = 9;
  EXPECT_FALSE(from_kernel_frame(k, CAN_MTU)) << "classic length 9";
  k.len = 4;
  EXPECT_FALSE(from_kernel_frame(k, 20)) << "neither MTU";
  EXPECT_TRUE(from_kernel_frame(k, CAN_MTU));
}

can_frame err(canid_t cls, std::uint8_t d1 = 0, std::uint8_t tec = 0, std::uint8_t rec = 0) {
  can_frame k{};
  k.can_id = CAN_ERR_FLAG | cls;
  k.len = CAN_ERR_DLC;
  k.data[1] = d1;
  k.data[6] = tec;
  k.data[7] = rec;
  return k;
}

TEST(SocketCanErrorFrame, BusOff) {
  const auto i = decode_can_error_frame(err(CAN_ERR_BUSOFF));
  ASSERT_TRUE(i.state);
  EXPECT_EQ(*i.state, hal::CanErrorState::bus_off);
}

TEST(SocketCanErrorFrame, ControllerWarningAndPassive) {
  auto i = decode_can_error_frame(err(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_WARNING));
  ASSERT_TRUE(i.state);
  EXPECT_EQ(*i.state, hal::CanErrorState::warning);
  i = decode_can_error_frame(err(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_WARNING));
  EXPECT_EQ(*i.state, hal::CanErrorState::warning);
  i = decode_can_error_frame(err(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_PASSIVE));
  EXPECT_EQ(*i.state, hal::CanErrorState::passive);
  i = decode_can_error_frame(err(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_PASSIVE | CAN_ERR_CRTL_RX_WARNING));
  EXPECT_EQ(*i.state, hal::CanErrorState::passive) << "the more severe wins";
  i = decode_can_error_frame(err(CAN_ERR_CRTL, CAN_ERR_CRTL_ACTIVE));
  EXPECT_EQ(*i.state, hal::CanErrorState::active);
}

TEST(SocketCanErrorFrame, RestartedIsActiveButBusOffInTheSameFrameWins) {
  auto i = decode_can_error_frame(err(CAN_ERR_RESTARTED));
  ASSERT_TRUE(i.state);
  EXPECT_EQ(*i.state, hal::CanErrorState::active);
  i = decode_can_error_frame(err(CAN_ERR_RESTARTED | CAN_ERR_BUSOFF));
  EXPECT_EQ(*i.state, hal::CanErrorState::bus_off);
}

TEST(SocketCanErrorFrame, CountersGiveTheState) {
  auto i = decode_can_error_frame(err(CAN_ERR_CNT, 0, 100, 0));
  ASSERT_TRUE(i.state);
  EXPECT_EQ(*i.state, hal::CanErrorState::warning);
  i = decode_can_error_frame(err(CAN_ERR_CNT, 0, 5, 130));
  EXPECT_EQ(*i.state, hal::CanErrorState::passive);
  i = decode_can_error_frame(err(CAN_ERR_CNT, 0, 95, 10));
  EXPECT_EQ(*i.state, hal::CanErrorState::active);
  EXPECT_EQ(can_state_from_counters(127, 0), hal::CanErrorState::warning);
  EXPECT_EQ(can_state_from_counters(128, 0), hal::CanErrorState::passive);
}

TEST(SocketCanErrorFrame, OtherClassesLeaveTheStateAlone) {
  EXPECT_FALSE(decode_can_error_frame(err(CAN_ERR_LOSTARB)).state);
  EXPECT_FALSE(decode_can_error_frame(err(CAN_ERR_PROT | CAN_ERR_ACK)).state);
  const auto o = decode_can_error_frame(err(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_OVERFLOW));
  EXPECT_FALSE(o.state);
  EXPECT_TRUE(o.controller_rx_overflow);
  can_frame data{};
  data.can_id = CAN_ERR_BUSOFF;  // the class bit without CAN_ERR_FLAG is a data frame id
  EXPECT_FALSE(decode_can_error_frame(data).state);
}

TEST(SocketCanRxCmsgs, TimestampAndDropCounter) {
  alignas(cmsghdr) char buf[CMSG_SPACE(3 * sizeof(timespec)) + CMSG_SPACE(sizeof(std::uint32_t))] = {};
  msghdr msg{};
  msg.msg_control = buf;
  msg.msg_controllen = sizeof buf;
  msg.msg_flags = MSG_DONTROUTE;
  cmsghdr* c = CMSG_FIRSTHDR(&msg);
  c->cmsg_level = SOL_SOCKET;
  c->cmsg_type = SO_TIMESTAMPING;
  c->cmsg_len = CMSG_LEN(3 * sizeof(timespec));
  const timespec ts[3] = {{1700000000, 123456789}, {0, 0}, {0, 0}};
  std::memcpy(CMSG_DATA(c), ts, sizeof ts);
  c = CMSG_NXTHDR(&msg, c);
  ASSERT_NE(c, nullptr);
  c->cmsg_level = SOL_SOCKET;
  c->cmsg_type = SO_RXQ_OVFL;
  c->cmsg_len = CMSG_LEN(sizeof(std::uint32_t));
  const std::uint32_t drops = 42;
  std::memcpy(CMSG_DATA(c), &drops, sizeof drops);

  CanRxMeta meta;
  parse_can_rx_cmsgs(msg, meta);
  EXPECT_EQ(meta.t_realtime_ns, 1700000000123456789LL);
  EXPECT_TRUE(meta.has_drop_count);
  EXPECT_EQ(meta.drop_count, 42U);
  EXPECT_TRUE(meta.own_host);
}

TEST(SocketCanRxCmsgs, NoControlMessagesLeaveDefaults) {
  msghdr msg{};
  CanRxMeta meta;
  parse_can_rx_cmsgs(msg, meta);
  EXPECT_EQ(meta.t_realtime_ns, -1);
  EXPECT_FALSE(meta.has_drop_count);
  EXPECT_FALSE(meta.own_host);
}

}  // namespace
}  // namespace vio::drivers
