#pragma once
// CanSocketOps: the few system calls SocketCanBus makes, behind an interface so host tests can
// fake the kernel (this machine's kernel may have no CAN at all) and drive every error path:
// EAGAIN/ENOBUFS from a full transmit queue, ENETDOWN from an interface taken down, missing
// timestamps, receive-queue overflows. LinuxCanSocketOps is the real thing.
//
// Every call is noexcept, allocates nothing and reports failure as a negative errno, so the
// driver can call them from real-time threads.
#include <sys/socket.h>

#include <cstddef>
#include <cstdint>
#include <sys/types.h>

namespace vio::drivers {

// What the socket is opened with (all CAN_RAW / SOL_SOCKET options, see
// Documentation/networking/can.rst 4.1 "RAW protocol sockets with can_filters").
struct CanSocketParams {
  const char* interface = nullptr;    // name, for diagnostics
  int ifindex = 0;                    // bind target (sockaddr_can.can_ifindex)
  bool fd_frames = false;             // CAN_RAW_FD_FRAMES
  const void* filters = nullptr;      // struct can_filter[filter_count] for CAN_RAW_FILTER;
  std::size_t filter_count = 0;       //   nullptr: keep the kernel default (every data frame)
  std::uint32_t error_mask = 0;       // CAN_RAW_ERR_FILTER (0: no error frames)
  bool timestamps = true;             // SO_TIMESTAMPING software receive timestamps
  bool rx_overflow_count = true;      // SO_RXQ_OVFL drop counter on each message
  bool receive_own = false;           // CAN_RAW_RECV_OWN_MSGS
  int rcvbuf_bytes = 0;               // SO_RCVBUF, 0 = kernel default
};

// Result of open(): a descriptor, or the errno and the step that failed (for error messages).
struct CanSocketOpenResult {
  int fd = -1;
  int error = 0;                      // errno of the failed step, 0 on success
  const char* step = "";              // "socket(PF_CAN, SOCK_RAW, CAN_RAW)", "bind", ...
};

// Per-message metadata from recvmsg() control messages.
struct CanRxMeta {
  std::int64_t t_realtime_ns = -1;    // SO_TIMESTAMPING software stamp (CLOCK_REALTIME), -1 if none
  bool has_drop_count = false;
  std::uint32_t drop_count = 0;       // SO_RXQ_OVFL: frames this socket lost so far (cumulative)
  bool own_host = false;              // MSG_DONTROUTE: sent from this host (local loopback)
};

// Interface status from SIOCGIFFLAGS / SIOCGIFMTU.
struct CanLinkInfo {
  bool up = false;       // IFF_UP: administratively up
  bool running = false;  // IFF_RUNNING: carrier; a CAN driver drops it in bus-off
  int mtu = 0;           // CAN_MTU (16) classic, CANFD_MTU (72) FD capable
};

class CanSocketOps {
 public:
  virtual ~CanSocketOps() = default;

  // Index of the interface, or -errno (-ENODEV when there is none of that name).
  virtual int interface_index(const char* name) noexcept = 0;
  // Flags and MTU of the interface, or -errno.
  virtual int link_info(const char* name, CanLinkInfo& out) noexcept = 0;
  // A new non-blocking raw CAN socket with the options set and bound to p.ifindex.
  virtual CanSocketOpenResult open(const CanSocketParams& p) noexcept = 0;
  // Makes descriptor `target` refer to the socket of `replacement` and closes `replacement`
  // (dup2): the number other threads use stays valid while the socket under it is swapped.
  virtual int replace(int target, int replacement) noexcept = 0;
  virtual void close(int fd) noexcept = 0;
  // One frame of `size` bytes, never blocking (MSG_DONTWAIT): bytes written or -errno.
  virtual ssize_t send(int fd, const void* frame, std::size_t size) noexcept = 0;
  // One frame, never blocking: bytes read or -errno (-EAGAIN when nothing is queued).
  virtual ssize_t receive(int fd, void* frame, std::size_t capacity, CanRxMeta& meta) noexcept = 0;
  // Waits for the socket to become readable (or to report an error): 1 ready, 0 timeout, -errno.
  virtual int wait_readable(int fd, std::int64_t timeout_ns) noexcept = 0;
  virtual void sleep_until_ns(std::int64_t t_ns) noexcept = 0;  // CLOCK_MONOTONIC
  virtual std::int64_t monotonic_ns() noexcept = 0;
  virtual std::int64_t realtime_ns() noexcept = 0;
};

// Fills meta from the control messages of a received msghdr (SO_TIMESTAMPING: the first of the
// three timespecs is the software stamp, linux/errqueue.h struct scm_timestamping; SO_RXQ_OVFL: a
// uint32 drop counter) and msg_flags. Fields without a message keep their defaults.
void parse_can_rx_cmsgs(const msghdr& msg, CanRxMeta& meta) noexcept;

// The real system calls.
class LinuxCanSocketOps final : public CanSocketOps {
 public:
  int interface_index(const char* name) noexcept override;
  int link_info(const char* name, CanLinkInfo& out) noexcept override;
  CanSocketOpenResult open(const CanSocketParams& p) noexcept override;
  int replace(int target, int replacement) noexcept override;
  void close(int fd) noexcept override;
  ssize_t send(int fd, const void* frame, std::size_t size) noexcept override;
  ssize_t receive(int fd, void* frame, std::size_t capacity, CanRxMeta& meta) noexcept override;
  int wait_readable(int fd, std::int64_t timeout_ns) noexcept override;
  void sleep_until_ns(std::int64_t t_ns) noexcept override;
  std::int64_t monotonic_ns() noexcept override;
  std::int64_t realtime_ns() noexcept override;

  // A process-wide instance (the class has no state).
  static LinuxCanSocketOps& instance() noexcept;
};

}  // namespace vio::drivers
