#pragma once
// SocketCanBus: hal::CanBus on a Linux raw CAN socket (PF_CAN, SOCK_RAW, CAN_RAW) bound to one
// interface (can0, vcan0, ...). Classic CAN and CAN FD (CAN_RAW_FD_FRAMES, BRS), receive filters
// (CAN_RAW_FILTER), kernel receive timestamps (SO_TIMESTAMPING), error frames decoded into the
// fault confinement state, and recovery from an interface that went down.
//
// Transmit never blocks the caller (the pose publisher runs on a real-time thread): frames are
// written with MSG_DONTWAIT; when the kernel refuses one for a full queue (EAGAIN: the socket's
// send buffer; ENOBUFS: the interface's qdisc, txqueuelen) it goes into a bounded user-space
// queue, preallocated here, and is retried before every later send() and on poll_tx(). A queued
// frame that misses its deadline is dropped and counted: a stale pose is worse than none.
//
// Receive timestamps: the kernel stamps each frame in the receive path (software stamp, CLOCK_
// REALTIME, as SO_TIMESTAMPING delivers it); t_ns is that instant mapped onto CLOCK_MONOTONIC by
// the offset between the two clocks read right after recvmsg(). A wall-clock step between the
// frame's arrival and that read shifts one stamp by the step; frames without a stamp get the
// monotonic time of the read (counted in rx_timestamp_missing).
//
// Down and back: ENETDOWN/ENXIO/ENODEV from the kernel (or a socket error after NETDEV_DOWN) put
// the bus in CanErrorState::down; send() then returns no_device at once and receive() waits out
// its timeout. Every back-off period (doubling from reopen_backoff_min_ns to ..._max_ns) either
// call probes the interface (SIOCGIFFLAGS) and, once it is up again, opens a fresh socket and
// swaps it in under the same descriptor number (dup2), so the other thread is never left with a
// closed or reused descriptor. Bus-off recovers the same way once the driver restores the carrier
// (IFF_RUNNING) or a CAN_ERR_RESTARTED error frame arrives.
//
// Own frames: the kernel loops every sent frame back to the other sockets of the host (so candump
// sees them); with receive_own_frames false (CAN_RAW_RECV_OWN_MSGS off, the default) this bus does
// not receive what it sent itself.
//
// Threads: send()/send_before()/poll_tx() from one thread, receive() from one other thread, the
// rest from any. After construction nothing allocates.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <linux/can.h>

#include "vio/drivers/socketcan/can_socket_ops.hpp"
#include "vio/drivers/socketcan/socketcan_frame.hpp"
#include "vio/hal/can_bus.hpp"

namespace vio::drivers {

// Accept frames whose identifier matches `id` in the bits set in `mask` (CAN_RAW_FILTER:
// received_id & mask == id & mask), of the given width; data frames only.
struct CanIdFilter {
  std::uint32_t id = 0;
  std::uint32_t mask = 0;
  bool extended = false;
};

struct SocketCanConfig {
  std::string interface = "can0";
  bool fd = false;                        // CAN FD frames; needs an FD interface (MTU 72)
  std::vector<CanIdFilter> filters;       // empty: every data frame; at most CAN_RAW_FILTER_MAX
  bool error_frames = true;               // CAN_RAW_ERR_FILTER = CAN_ERR_MASK, decoded into the state
  bool kernel_timestamps = true;          // SO_TIMESTAMPING software receive stamps
  bool receive_own_frames = false;        // CAN_RAW_RECV_OWN_MSGS
  int rcvbuf_bytes = 0;                   // SO_RCVBUF, 0 = kernel default
  std::size_t tx_queue_capacity = 64;     // user-space queue behind a full kernel queue
  std::int64_t tx_deadline_ns = 20'000'000;          // send(): frame dropped if not out by then
  std::int64_t reopen_backoff_min_ns = 10'000'000;   // first probe 10 ms after going down
  std::int64_t reopen_backoff_max_ns = 1'000'000'000;
};

// Everything the bus counts; the hal::CanStats fields first (same meaning), then the driver's own.
struct SocketCanStats {
  hal::CanStats hal;
  std::uint64_t tx_kernel_busy = 0;        // writes refused with EAGAIN/ENOBUFS (frame then queued)
  std::uint64_t tx_queued = 0;             // frames that went through the user-space queue
  std::uint64_t tx_sent_from_queue = 0;    // of those, written later
  std::uint64_t tx_dropped_stale = 0;      // of those, dropped past their deadline (also tx_errors)
  std::uint64_t tx_dropped_down = 0;       // sends refused while down (also tx_errors)
  std::uint64_t error_frames = 0;          // error frames received
  std::uint64_t controller_rx_overflows = 0;  // CAN_ERR_CRTL_RX_OVERFLOW reports
  std::uint64_t rx_timestamp_missing = 0;  // frames without a kernel stamp
  std::uint64_t down_events = 0;           // transitions into `down`
  std::uint64_t link_probes = 0;           // recovery probes made
  std::uint64_t reopens = 0;               // sockets reopened after `down`
  std::uint64_t reopen_failures = 0;       // probes or reopens that found the interface still unusable
};

class SocketCanBus final : public hal::CanBus {
 public:
  // Opens and binds the socket. Throws std::invalid_argument for a bad configuration (interface
  // name empty, longer than 15 characters; too many filters; an id or mask beyond its width) and
  // std::runtime_error naming the interface for what the system refuses, e.g.
  // "CAN interface 'vcan9' not found (ENODEV)", "'lo' is not a CAN interface",
  // "CAN interface 'vcan0' has MTU 16: not CAN FD capable (ip link set vcan0 mtu 72)".
  explicit SocketCanBus(SocketCanConfig config, CanSocketOps& ops = LinuxCanSocketOps::instance());
  ~SocketCanBus() override;
  SocketCanBus(const SocketCanBus&) = delete;
  SocketCanBus& operator=(const SocketCanBus&) = delete;

  // send_before(f, now + config.tx_deadline_ns).
  [[nodiscard]] hal::IoStatus send(const hal::CanFrame& f) override;
  // ok: written, or queued behind a full kernel queue (it will be written by deadline_ns or
  // dropped); would_block: the user-space queue is full too; bad_data: invalid frame;
  // unsupported: an FD frame on a classic bus; no_device: down; io_error: bus-off or a write error.
  [[nodiscard]] hal::IoStatus send_before(const hal::CanFrame& f, std::int64_t deadline_ns);
  // Retries queued frames (dropping stale ones); returns how many are still queued. Call it from
  // the send thread when there is nothing new to send.
  std::size_t poll_tx();

  // ok; timeout; no_device when down (after waiting out the timeout for a recovery); io_error on
  // entering bus-off and at the timeout while bus-off. Error frames are consumed, not returned.
  [[nodiscard]] hal::IoStatus receive(hal::CanFrame& out, std::int64_t timeout_ns) override;

  [[nodiscard]] hal::CanErrorState error_state() const override;
  [[nodiscard]] hal::CanStats stats() const override;
  [[nodiscard]] SocketCanStats detailed_stats() const;
  [[nodiscard]] std::size_t tx_pending() const noexcept;
  [[nodiscard]] const SocketCanConfig& config() const noexcept { return config_; }

 private:
  using Counter = std::atomic<std::uint64_t>;
  struct QueuedFrame {
    canfd_frame frame{};
    std::size_t size = 0;
    std::int64_t deadline_ns = 0;
  };
  enum class WriteResult : std::uint8_t { sent, busy, down, failed };

  static void bump(Counter& c, std::uint64_t n = 1U) noexcept { c.fetch_add(n, std::memory_order_relaxed); }
  [[nodiscard]] CanSocketParams socket_params(int ifindex) const noexcept;
  WriteResult write_frame(const canfd_frame& frame, std::size_t size) noexcept;
  void flush_queue(std::int64_t now_ns) noexcept;
  bool enqueue(const canfd_frame& frame, std::size_t size, std::int64_t deadline_ns) noexcept;
  void enter_down(std::int64_t now_ns) noexcept;
  // Probes (at most once per back-off period) and recovers from down / bus-off; returns the state.
  hal::CanErrorState try_recover(std::int64_t now_ns) noexcept;
  void apply_error_frame(const canfd_frame& k) noexcept;

  SocketCanConfig config_;
  CanSocketOps& ops_;
  std::vector<can_filter> kernel_filters_;  // built once; reopen reuses it
  int fd_ = -1;                             // the number never changes (reopen swaps with dup2)

  std::atomic<hal::CanErrorState> state_{hal::CanErrorState::active};
  std::atomic<std::int64_t> next_probe_ns_{0};
  std::atomic<std::int64_t> backoff_ns_{0};
  std::atomic_flag recovering_ = ATOMIC_FLAG_INIT;
  std::atomic<std::uint32_t> last_drop_count_{0};
  std::atomic<bool> drop_count_reset_{false};

  // Transmit queue: a ring owned by the send thread; the count is read by tx_pending().
  std::vector<QueuedFrame> queue_;
  std::size_t queue_head_ = 0;
  std::atomic<std::size_t> queue_count_{0};

  Counter tx_frames_{0}, rx_frames_{0}, tx_errors_{0}, tx_queue_full_{0}, rx_errors_{0},
      rx_overruns_{0}, bad_frames_{0};
  Counter tx_kernel_busy_{0}, tx_queued_{0}, tx_sent_from_queue_{0}, tx_dropped_stale_{0},
      tx_dropped_down_{0}, error_frames_{0}, controller_rx_overflows_{0}, rx_timestamp_missing_{0},
      down_events_{0}, link_probes_{0}, reopens_{0}, reopen_failures_{0};
};

}  // namespace vio::drivers
