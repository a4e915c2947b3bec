// SocketCanBus against the real kernel: vcan0 in a qemu guest (tests/hil/run-guest.sh), which
// runs this binary as root with vcan0 up at MTU 72. It reconfigures vcan0 (down/up, qdiscs) and
// puts it back after each case. Under TCG emulation the timings printed here show that calls
// return promptly, not real-time latencies.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "vio/drivers/socketcan/socketcan_bus.hpp"
#include "vio/firmware/candump_log_writer.hpp"
#include "vio/rt/alloc_guard.hpp"
#include "vio/rt/clock.hpp"

namespace vio::drivers {
namespace {

constexpr std::int64_t ms = 1'000'000;
constexpr const char* iface = "vcan0";

int sh(const std::string& cmd) {
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

SocketCanConfig config(bool fd = false) {
  SocketCanConfig c;
  c.interface = iface;
  c.fd = fd;
  c.tx_queue_capacity = 16;
  c.reopen_backoff_min_ns = 10 * ms;
  c.reopen_backoff_max_ns = 200 * ms;
  return c;
}

hal::CanFrame frame(std::uint32_t id, std::uint8_t len, bool ext = false, bool fd = false, bool brs = false) {
  hal::CanFrame f;
  f.id = id;
  f.len = len;
  f.extended = ext;
  f.fd = fd;
  f.brs = brs;
  for (std::uint8_t i = 0; i < len; ++i) {
    f.data[i] = static_cast<std::uint8_t>(0x11U * (i % 15U) + id);
  }
  return f;
}

void expect_same(const hal::CanFrame& a, const hal::CanFrame& b) {
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.extended, b.extended);
  EXPECT_EQ(a.fd, b.fd);
  EXPECT_EQ(a.brs, b.brs);
  ASSERT_EQ(a.len, b.len);
  EXPECT_EQ(0, std::memcmp(a.data.data(), b.data.data(), a.len)) << "id 0x" << std::hex << a.id;
}

// Drains what is queued for a bus (frames left over by an earlier case).
void drain(SocketCanBus& bus) {
  hal::CanFrame f;
  while (bus.receive(f, 0) == hal::IoStatus::ok) {
  }
}

class SocketCanHil : public ::testing::Test {
 protected:
  void SetUp() override {
    if (geteuid() != 0 || sh("/usr/bin/ip link show vcan0 > /dev/null 2>&1") != 0) {
      GTEST_SKIP() << "needs root and vcan0 (run through tests/hil/run-guest.sh)";
    }
  }
  void TearDown() override {
    // Back to the state run-guest.sh set up, whatever the case did.
    (void)sh("/usr/bin/tc qdisc del dev vcan0 root > /dev/null 2>&1; /usr/bin/ip link set vcan0 up");
  }
};

TEST_F(SocketCanHil, ClassicRoundTripWithKernelTimestamps) {
  SocketCanBus tx(config());
  SocketCanBus rx(config());
  const std::vector<hal::CanFrame> sent{frame(0x123, 8), frame(0x1ABCDEF0, 5, true), frame(0x7FF, 0)};
  const std::int64_t t0 = rt::monotonic_now_ns();
  for (const auto& f : sent) {
    ASSERT_EQ(tx.send(f), hal::IoStatus::ok);
  }
  for (const auto& f : sent) {
    hal::CanFrame got;
    ASSERT_EQ(rx.receive(got, 1000 * ms), hal::IoStatus::ok);
    const std::int64_t t1 = rt::monotonic_now_ns();
    expect_same(got, f);
    EXPECT_GE(got.t_ns, t0 - 1 * ms) << "kernel stamp mapped onto CLOCK_MONOTONIC";
    EXPECT_LE(got.t_ns, t1);
    std::printf("rx 0x%X stamp %.1f us after the first send, read %.1f us after the stamp\n", got.id,
                rt::us_from_ns(got.t_ns - t0), rt::us_from_ns(t1 - got.t_ns));
  }
  const SocketCanStats s = rx.detailed_stats();
  EXPECT_EQ(s.hal.rx_frames, 3U);
  EXPECT_EQ(s.rx_timestamp_missing, 0U);
  EXPECT_EQ(tx.stats().tx_frames, 3U);
  hal::CanFrame none;
  EXPECT_EQ(tx.receive(none, 20 * ms), hal::IoStatus::timeout) << "no own frames by default";
}

TEST_F(SocketCanHil, FdRoundTripWithBrs) {
  SocketCanBus tx(config(true));
  SocketCanBus rx(config(true));
  const std::vector<hal::CanFrame> sent{frame(0x310, 64, false, true, true), frame(0x311, 12, false, true, false),
                                        frame(0x1234567, 48, true, true, true), frame(0x312, 8)};
  for (const auto& f : sent) {
    ASSERT_EQ(tx.send(f), hal::IoStatus::ok);
  }
  for (const auto& f : sent) {
    hal::CanFrame got;
    ASSERT_EQ(rx.receive(got, 1000 * ms), hal::IoStatus::ok);
    expect_same(got, f);
  }
}

TEST_F(SocketCanHil, ClassicBusRefusesFdFramesAndSkipsThem) {
  SocketCanBus fd_tx(config(true));
  SocketCanBus classic_rx(config(false));
  EXPECT_EQ(classic_rx.send(frame(0x1, 12, false, true)), hal::IoStatus::unsupported);
  ASSERT_EQ(fd_tx.send(frame(0x2, 16, false, true)), hal::IoStatus::ok);  // not delivered to a classic socket
  ASSERT_EQ(fd_tx.send(frame(0x3, 4)), hal::IoStatus::ok);
  hal::CanFrame got;
  ASSERT_EQ(classic_rx.receive(got, 1000 * ms), hal::IoStatus::ok);
  EXPECT_EQ(got.id, 0x3U);
}

TEST_F(SocketCanHil, ReceiveFiltersSelectFrames) {
  SocketCanConfig c = config();
  c.filters = {{0x100, 0x7F0, false}, {0x18FF0000, 0x1FFF0000, true}};
  SocketCanBus rx(c);
  SocketCanBus tx(config());
  for (const auto& f : {frame(0x105, 1), frame(0x200, 1), frame(0x105, 1, true), frame(0x18FF1234, 2, true),
                        frame(0x10F, 3)}) {
    ASSERT_EQ(tx.send(f), hal::IoStatus::ok);
  }
  std::vector<std::uint32_t> ids;
  hal::CanFrame got;
  while (rx.receive(got, 200 * ms) == hal::IoStatus::ok) {
    ids.push_back(got.id | (got.extended ? 0x80000000U : 0U));
  }
  EXPECT_EQ(ids, (std::vector<std::uint32_t>{0x105, 0x98FF1234U, 0x10F}));
}

TEST_F(SocketCanHil, CandumpSeesOurFrames) {
  SocketCanBus tx(config(true));
  ASSERT_EQ(sh("rm -f /tmp/cd.log; (candump -L -n 2 vcan0 > /tmp/cd.log &) ; sleep 0.5"), 0);
  hal::CanFrame c = frame(0x321, 4);
  c.data = {0xDE, 0xAD, 0xBE, 0xEF};
  hal::CanFrame f = frame(0x310, 12, false, true, true);
  ASSERT_EQ(tx.send(c), hal::IoStatus::ok);
  ASSERT_EQ(tx.send(f), hal::IoStatus::ok);
  std::string log;
  for (int i = 0; i < 50 && std::count(log.begin(), log.end(), '\n') < 2; ++i) {
    usleep(100'000);
    log = slurp("/tmp/cd.log");
  }
  std::printf("candump -L:\n%s", log.c_str());
  EXPECT_NE(log.find(" vcan0 321#DEADBEEF\n"), std::string::npos);
  // Flags nibble: BRS (1), plus FDF (4) on kernels that mark every FD frame with it.
  std::string fd_line = "##";
  char hex[3];
  for (int i = 0; i < 12; ++i) {
    std::snprintf(hex, sizeof hex, "%02X", f.data[static_cast<std::size_t>(i)]);
    fd_line += hex;
  }
  const bool brs = log.find(" vcan0 310##1" + fd_line.substr(2)) != std::string::npos ||
                   log.find(" vcan0 310##5" + fd_line.substr(2)) != std::string::npos;
  EXPECT_TRUE(brs) << "310##1" << fd_line.substr(2);
}

TEST_F(SocketCanHil, CansendReachesUs) {
  SocketCanBus rx(config(true));
  ASSERT_EQ(sh("cansend vcan0 1F334455#1122334455667788 && cansend vcan0 123##3AABBCCDDEEFF0011223344"), 0);
  hal::CanFrame got;
  ASSERT_EQ(rx.receive(got, 1000 * ms), hal::IoStatus::ok);
  hal::CanFrame want = frame(0x1F334455, 8, true);
  want.data = {0x11, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77, 0x88};
  expect_same(got, want);
  ASSERT_EQ(rx.receive(got, 1000 * ms), hal::IoStatus::ok);
  want = frame(0x123, 12, false, true, true);  // flags 3 = BRS | ESI (ESI is not kept)
  want.data = {0xAA, 0xBB, 0xCC, 0xDD, 0xEE, 0xFF, 0x00, 0x11, 0x22, 0x33, 0x44, 0x00};
  expect_same(got, want);
}

TEST_F(SocketCanHil, InterfaceDownDropsWithoutBlockingAndRecovers) {
  SocketCanBus tx(config());
  SocketCanBus rx(config());
  ASSERT_EQ(tx.send(frame(0x1, 1)), hal::IoStatus::ok);
  hal::CanFrame got;
  ASSERT_EQ(rx.receive(got, 1000 * ms), hal::IoStatus::ok);

  ASSERT_EQ(sh("/usr/bin/ip link set vcan0 down"), 0);
  std::int64_t worst_ns = 0;
  int no_device = 0;
  for (int i = 0; i < 1000; ++i) {
    const std::int64_t a = rt::monotonic_now_ns();
    no_device += tx.send(frame(0x2, 1)) == hal::IoStatus::no_device ? 1 : 0;
    worst_ns = std::max(worst_ns, rt::monotonic_now_ns() - a);
  }
  std::printf("down: 1000 sends, %d no_device, slowest send %.1f us\n", no_device, rt::us_from_ns(worst_ns));
  EXPECT_EQ(no_device, 1000);
  EXPECT_EQ(tx.error_state(), hal::CanErrorState::down);
  EXPECT_LT(worst_ns, 500 * ms) << "emulation jitter is tens of ms; a blocking send would wait for the interface";
  EXPECT_EQ(rx.receive(got, 100 * ms), hal::IoStatus::no_device);
  EXPECT_EQ(rx.error_state(), hal::CanErrorState::down);
  const SocketCanStats d = tx.detailed_stats();
  EXPECT_EQ(d.tx_dropped_down, 1000U);
  EXPECT_EQ(d.hal.tx_errors, 1000U);
  EXPECT_EQ(d.down_events, 1U);

  ASSERT_EQ(sh("/usr/bin/ip link set vcan0 up"), 0);
  const std::int64_t up = rt::monotonic_now_ns();
  // The receiver reopens its socket on its own; a frame sent before that lands on the old socket
  // and is lost with it, so wait for the receiver first.
  while (rx.error_state() == hal::CanErrorState::down && rt::monotonic_now_ns() - up < 3000 * ms) {
    (void)rx.receive(got, 10 * ms);
  }
  EXPECT_EQ(rx.error_state(), hal::CanErrorState::active);
  hal::IoStatus st = hal::IoStatus::no_device;
  while (st != hal::IoStatus::ok && rt::monotonic_now_ns() - up < 3000 * ms) {
    st = tx.send(frame(0x3, 3));
    if (st != hal::IoStatus::ok) {
      rt::sleep_for_ns(1 * ms);
    }
  }
  ASSERT_EQ(st, hal::IoStatus::ok);
  std::printf("tx recovered %.1f ms after ip link set up (reopens %llu)\n", rt::ms_from_ns(rt::monotonic_now_ns() - up),
              static_cast<unsigned long long>(tx.detailed_stats().reopens));
  ASSERT_EQ(rx.receive(got, 3000 * ms), hal::IoStatus::ok) << "the receiver recovers too";
  EXPECT_EQ(got.id, 0x3U);
  EXPECT_EQ(rx.error_state(), hal::CanErrorState::active);
  EXPECT_GE(tx.detailed_stats().reopens, 1U);
  EXPECT_GE(rx.detailed_stats().reopens, 1U);
}

// Floods a shaped interface; returns what the receiver got. Checks that no send blocks and that
// every frame is accounted for: received + lost by the receiving socket (SO_RXQ_OVFL) =
// accepted - dropped stale - still queued.
void flood_and_account(SocketCanBus& tx, SocketCanBus& rx, int n) {
  drain(rx);
  std::int64_t worst_ns = 0;
  int ok = 0, would_block = 0, other = 0;
  for (int i = 0; i < n; ++i) {
    const std::int64_t a = rt::monotonic_now_ns();
    const hal::IoStatus st = tx.send(frame(static_cast<std::uint32_t>(0x400 + (i % 256)), 8));
    worst_ns = std::max(worst_ns, rt::monotonic_now_ns() - a);
    ok += st == hal::IoStatus::ok ? 1 : 0;
    would_block += st == hal::IoStatus::would_block ? 1 : 0;
    other += st != hal::IoStatus::ok && st != hal::IoStatus::would_block ? 1 : 0;
  }
  const std::int64_t t_end = rt::monotonic_now_ns() + 300 * ms;  // let the queue drain or go stale
  while (tx.poll_tx() > 0U && rt::monotonic_now_ns() < t_end) {
    rt::sleep_for_ns(1 * ms);
  }
  std::uint64_t received = 0;
  hal::CanFrame got;
  while (rx.receive(got, 500 * ms) == hal::IoStatus::ok) {
    ++received;
  }
  // The socket's drop count travels with each frame as it was when the frame was queued; one
  // marker frame after the flood carries the drops of its tail.
  const SocketCanStats s = tx.detailed_stats();
  EXPECT_EQ(tx.send(frame(0x7F0, 1)), hal::IoStatus::ok);
  ASSERT_EQ(rx.receive(got, 1000 * ms), hal::IoStatus::ok);
  EXPECT_EQ(got.id, 0x7F0U);
  const std::uint64_t rx_lost = rx.stats().rx_overruns;
  std::printf("flood %d: ok %d would_block %d other %d | kernel busy %llu queued %llu sent_from_queue %llu "
              "stale %llu pending %zu | received %llu lost in the receive socket %llu | slowest send %.1f us\n",
              n, ok, would_block, other, static_cast<unsigned long long>(s.tx_kernel_busy),
              static_cast<unsigned long long>(s.tx_queued), static_cast<unsigned long long>(s.tx_sent_from_queue),
              static_cast<unsigned long long>(s.tx_dropped_stale), tx.tx_pending(),
              static_cast<unsigned long long>(received), static_cast<unsigned long long>(rx_lost), rt::us_from_ns(worst_ns));
  EXPECT_EQ(other, 0);
  EXPECT_EQ(static_cast<std::uint64_t>(ok), s.hal.tx_frames);
  EXPECT_EQ(static_cast<std::uint64_t>(would_block), s.hal.tx_queue_full);
  EXPECT_EQ(received + rx_lost + s.tx_dropped_stale + tx.tx_pending(), s.hal.tx_frames);
  EXPECT_LT(worst_ns, 500 * ms) << "emulation jitter is tens of ms; a blocking send would wait for the queue";
}

TEST_F(SocketCanHil, FullTransmitQueueQueuesDropsAndCounts) {
  // A token-bucket qdisc of 10 frames at ~60 frames/s stands in for a slow or congested bus:
  // the kernel refuses with ENOBUFS once it is full.
  ASSERT_EQ(sh("/usr/bin/tc qdisc add dev vcan0 root tbf rate 8kbit burst 256 limit 160"), 0);
  SocketCanBus tx(config());
  SocketCanBus rx(config());
  flood_and_account(tx, rx, 400);
  const SocketCanStats s = tx.detailed_stats();
  EXPECT_GT(s.tx_kernel_busy, 0U) << "ENOBUFS/EAGAIN path";
  EXPECT_GT(s.tx_queued, 0U);
  EXPECT_GT(s.tx_dropped_stale, 0U) << "at 60 frames/s the 20 ms deadline passes";
  EXPECT_GT(s.hal.tx_queue_full, 0U);
}

TEST_F(SocketCanHil, TxQueueLenOneFlood) {
  // The plain knob: txqueuelen 1 (pfifo_fast with one slot, attached when the link comes up).
  // vcan transmits synchronously, so the queue rarely holds a frame; whatever the kernel does,
  // nothing may block and every frame must be accounted for.
  ASSERT_EQ(sh("/usr/bin/ip link set vcan0 down && /usr/bin/ip link set vcan0 txqueuelen 1 && /usr/bin/ip link set vcan0 up"), 0);
  SocketCanBus tx(config());
  SocketCanBus rx(config());
  flood_and_account(tx, rx, 2000);
  (void)sh("/usr/bin/ip link set vcan0 down && /usr/bin/ip link set vcan0 txqueuelen 0 && /usr/bin/ip link set vcan0 up");
}

TEST_F(SocketCanHil, SendAndReceiveAllocateNothingOnRealSockets) {
  ASSERT_TRUE(rt::alloc_guard::replacement_active());
  SocketCanBus tx(config(true));
  SocketCanBus rx(config(true));
  hal::CanFrame got;
  ASSERT_EQ(tx.send(frame(0x10, 8)), hal::IoStatus::ok);  // warm-up
  ASSERT_EQ(rx.receive(got, 1000 * ms), hal::IoStatus::ok);
  int ok = 0;
  rt::AllocGuard guard;
  for (int i = 0; i < 200; ++i) {
    const bool fd = i % 2 == 0;
    ok += tx.send(frame(0x20, fd ? 64 : 8, false, fd, fd)) == hal::IoStatus::ok ? 1 : 0;
    ok += rx.receive(got, 1000 * ms) == hal::IoStatus::ok ? 1 : 0;
  }
  (void)rx.receive(got, 1 * ms);  // the timeout path
  EXPECT_EQ(guard.allocations(), 0U);
  EXPECT_EQ(ok, 400);
}

TEST_F(SocketCanHil, CanplayerReplaysACandumpLogWriterLogBitExactly) {
  std::vector<hal::CanFrame> frames;
  for (std::uint32_t i = 0; i < 20; ++i) {
    const bool fd = i % 3 == 0;
    const bool ext = i % 4 == 1;
    const std::uint8_t len = fd ? hal::can_dlc_to_len(static_cast<std::uint8_t>(i % 16), true)
                                : static_cast<std::uint8_t>(i % 9);
    frames.push_back(frame(ext ? 0x1000000U + i : 0x500U + i, len, ext, fd, fd && i % 2 == 0));
  }
  {
    firmware::CandumpLogWriter log("/tmp/replay.log", "vcan0");
    std::int64_t t = 1'700'000'000'000'000'000;
    for (const auto& f : frames) {
      ASSERT_TRUE(log.write(f, t));
      t += 2 * ms;
    }
    ASSERT_TRUE(log.flush());
  }
  SocketCanBus rx(config(true));
  drain(rx);
  ASSERT_EQ(sh("canplayer -I /tmp/replay.log"), 0) << slurp("/tmp/replay.log");
  for (const auto& f : frames) {
    hal::CanFrame got;
    ASSERT_EQ(rx.receive(got, 1000 * ms), hal::IoStatus::ok);
    expect_same(got, f);
  }
  hal::CanFrame extra;
  EXPECT_EQ(rx.receive(extra, 100 * ms), hal::IoStatus::timeout);
}

}  // namespace
}  // namespace vio::drivers
