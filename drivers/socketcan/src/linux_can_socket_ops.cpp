#include "vio/drivers/socketcan/can_socket_ops.hpp"

#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <linux/net_tstamp.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>

#include "vio/rt/clock.hpp"

namespace vio::drivers {
namespace {

int neg_errno() noexcept { return -errno; }

CanSocketOpenResult fail(int fd, const char* step) noexcept {
  CanSocketOpenResult r;
  r.error = errno;
  r.step = step;
  if (fd >= 0) {
    ::close(fd);
  }
  return r;
}

// Copies name into ifr_name; false when it does not fit (IFNAMSIZ includes the terminator).
bool set_ifr_name(ifreq& ifr, const char* name) noexcept {
  const std::size_t n = ::strnlen(name, IFNAMSIZ);
  if (n == 0 || n >= IFNAMSIZ) {
    return false;
  }
  std::memcpy(ifr.ifr_name, name, n);
  ifr.ifr_name[n] = '\0';
  return true;
}

}  // namespace

void parse_can_rx_cmsgs(const msghdr& msg, CanRxMeta& meta) noexcept {
  meta.own_host = (msg.msg_flags & MSG_DONTROUTE) != 0;
  // CMSG_NXTHDR takes a non-const msghdr; it only reads it.
  auto& m = const_cast<msghdr&>(msg);
  for (cmsghdr* c = CMSG_FIRSTHDR(&m); c != nullptr; c = CMSG_NXTHDR(&m, c)) {
    if (c->cmsg_level != SOL_SOCKET) {
      continue;
    }
    if (c->cmsg_type == SO_TIMESTAMPING && c->cmsg_len >= CMSG_LEN(sizeof(timespec))) {
      timespec ts[3] = {};
      const std::size_t n = c->cmsg_len - CMSG_LEN(0) < sizeof ts ? c->cmsg_len - CMSG_LEN(0) : sizeof ts;
      std::memcpy(ts, CMSG_DATA(c), n);  // CMSG_DATA may be unaligned for timespec: copy out
      if (ts[0].tv_sec != 0 || ts[0].tv_nsec != 0) {
        meta.t_realtime_ns = rt::ns_from_timespec(ts[0]);
      }
    } else if (c->cmsg_type == SO_RXQ_OVFL && c->cmsg_len >= CMSG_LEN(sizeof(std::uint32_t))) {
      std::memcpy(&meta.drop_count, CMSG_DATA(c), sizeof(std::uint32_t));
      meta.has_drop_count = true;
    }
  }
}

int LinuxCanSocketOps::interface_index(const char* name) noexcept {
  // if_nametoindex() opens a throw-away socket and asks SIOCGIFINDEX; it does not allocate.
  const unsigned idx = ::if_nametoindex(name);
  if (idx == 0U) {
    return errno != 0 ? neg_errno() : -ENODEV;
  }
  return static_cast<int>(idx);
}

int LinuxCanSocketOps::link_info(const char* name, CanLinkInfo& out) noexcept {
  ifreq ifr{};
  if (!set_ifr_name(ifr, name)) {
    return -EINVAL;
  }
  // Any socket can ask the device ioctls (net/socket.c falls back to dev_ioctl()); an AF_UNIX
  // datagram socket exists on every kernel, with or without CAN.
  const int s = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (s < 0) {
    return neg_errno();
  }
  int rc = 0;
  if (::ioctl(s, SIOCGIFFLAGS, &ifr) < 0) {
    rc = neg_errno();
  } else {
    const auto flags = static_cast<unsigned>(ifr.ifr_flags);
    out.up = (flags & IFF_UP) != 0U;
    out.running = (flags & IFF_RUNNING) != 0U;
    if (::ioctl(s, SIOCGIFMTU, &ifr) < 0) {
      rc = neg_errno();
    } else {
      out.mtu = ifr.ifr_mtu;
    }
  }
  ::close(s);
  return rc;
}

CanSocketOpenResult LinuxCanSocketOps::open(const CanSocketParams& p) noexcept {
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) {
    return fail(-1, "socket(PF_CAN, SOCK_RAW, CAN_RAW)");
  }
  const int on = 1;
  if (p.fd_frames && ::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on) < 0) {
    return fail(fd, "setsockopt(CAN_RAW_FD_FRAMES)");
  }
  if (p.filters != nullptr &&
      ::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, p.filters,
                   static_cast<socklen_t>(p.filter_count * sizeof(can_filter))) < 0) {
    return fail(fd, "setsockopt(CAN_RAW_FILTER)");
  }
  if (p.receive_own && ::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &on, sizeof on) < 0) {
    return fail(fd, "setsockopt(CAN_RAW_RECV_OWN_MSGS)");
  }
  const can_err_mask_t err_mask = p.error_mask;
  if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask) < 0) {
    return fail(fd, "setsockopt(CAN_RAW_ERR_FILTER)");
  }
  if (p.timestamps) {
    const int flags = SOF_TIMESTAMPING_RX_SOFTWARE | SOF_TIMESTAMPING_SOFTWARE;
    if (::setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPING, &flags, sizeof flags) < 0) {
      return fail(fd, "setsockopt(SO_TIMESTAMPING)");
    }
  }
  if (p.rx_overflow_count && ::setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on) < 0) {
    return fail(fd, "setsockopt(SO_RXQ_OVFL)");
  }
  if (p.rcvbuf_bytes > 0 &&
      ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &p.rcvbuf_bytes, sizeof p.rcvbuf_bytes) < 0) {
    return fail(fd, "setsockopt(SO_RCVBUF)");
  }
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = p.ifindex;
  // sockaddr_can is the address type bind() takes for PF_CAN (the sockets API's cast).
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) < 0) {
    return fail(fd, "bind");
  }
  CanSocketOpenResult r;
  r.fd = fd;
  return r;
}

int LinuxCanSocketOps::replace(int target, int replacement) noexcept {
  if (::dup3(replacement, target, O_CLOEXEC) < 0) {
    const int e = neg_errno();
    ::close(replacement);
    return e;
  }
  ::close(replacement);
  return 0;
}

void LinuxCanSocketOps::close(int fd) noexcept {
  if (fd >= 0) {
    ::close(fd);
  }
}

ssize_t LinuxCanSocketOps::send(int fd, const void* frame, std::size_t size) noexcept {
  const ssize_t n = ::send(fd, frame, size, MSG_DONTWAIT | MSG_NOSIGNAL);
  return n < 0 ? neg_errno() : n;
}

ssize_t LinuxCanSocketOps::receive(int fd, void* frame, std::size_t capacity, CanRxMeta& meta) noexcept {
  // Room for SO_TIMESTAMPING (3 timespec) and SO_RXQ_OVFL (uint32), with headroom.
  alignas(cmsghdr) char control[CMSG_SPACE(3 * sizeof(timespec)) + CMSG_SPACE(sizeof(std::uint32_t)) + 64];
  iovec iov{frame, capacity};
  msghdr msg{};
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  msg.msg_control = control;
  msg.msg_controllen = sizeof control;
  const ssize_t n = ::recvmsg(fd, &msg, MSG_DONTWAIT);
  if (n < 0) {
    return neg_errno();
  }
  parse_can_rx_cmsgs(msg, meta);
  return n;
}

int LinuxCanSocketOps::wait_readable(int fd, std::int64_t timeout_ns) noexcept {
  pollfd p{fd, POLLIN, 0};
  const timespec ts = rt::timespec_from_ns(timeout_ns < 0 ? 0 : timeout_ns);
  int rc = 0;
  do {
    rc = ::ppoll(&p, 1, &ts, nullptr);
  } while (rc < 0 && errno == EINTR);
  return rc < 0 ? neg_errno() : (rc > 0 ? 1 : 0);
}

void LinuxCanSocketOps::sleep_until_ns(std::int64_t t_ns) noexcept { rt::sleep_until_ns(t_ns); }

std::int64_t LinuxCanSocketOps::monotonic_ns() noexcept { return rt::monotonic_now_ns(); }

std::int64_t LinuxCanSocketOps::realtime_ns() noexcept {
  timespec ts{};
  ::clock_gettime(CLOCK_REALTIME, &ts);
  return rt::ns_from_timespec(ts);
}

LinuxCanSocketOps& LinuxCanSocketOps::instance() noexcept {
  static LinuxCanSocketOps ops;
  return ops;
}

}  // namespace vio::drivers
