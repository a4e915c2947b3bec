#include "vio/drivers/socketcan/socketcan_bus.hpp"

#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include "vio/drivers/socketcan/can_error_frame.hpp"

namespace vio::drivers {
namespace {

std::string errno_name(int e) {
  const char* n = ::strerrorname_np(e);
  return n != nullptr ? std::string(n) : "errno " + std::to_string(e);
}

std::int64_t saturating_add(std::int64_t a, std::int64_t b) noexcept {
  if (b > 0 && a > std::numeric_limits<std::int64_t>::max() - b) {
    return std::numeric_limits<std::int64_t>::max();
  }
  return a + b;
}

bool is_down_errno(long e) noexcept { return e == -ENETDOWN || e == -ENXIO || e == -ENODEV; }
bool is_busy_errno(long e) noexcept { return e == -EAGAIN || e == -EWOULDBLOCK || e == -ENOBUFS; }

void validate(const SocketCanConfig& c) {
  const std::string& name = c.interface;
  if (name.empty() || name.size() >= IFNAMSIZ) {
    throw std::invalid_argument("SocketCanBus: interface name '" + name +
                                "' must be 1 to 15 characters (IFNAMSIZ)");
  }
  if (name.find_first_of(" \t\n/:") != std::string::npos) {
    throw std::invalid_argument("SocketCanBus: interface name '" + name +
                                "' holds white space, '/' or ':'");
  }
  if (c.filters.size() > CAN_RAW_FILTER_MAX) {
    throw std::invalid_argument("SocketCanBus: " + std::to_string(c.filters.size()) +
                                " receive filters for '" + name + "', at most " +
                                std::to_string(CAN_RAW_FILTER_MAX) + " (CAN_RAW_FILTER_MAX)");
  }
  for (std::size_t i = 0; i < c.filters.size(); ++i) {
    const CanIdFilter& f = c.filters[i];
    const std::uint32_t max = f.extended ? hal::can_ext_id_max : hal::can_std_id_max;
    if (f.id > max || f.mask > max) {
      throw std::invalid_argument("SocketCanBus: filters[" + std::to_string(i) + "] of '" + name +
                                  "': id or mask beyond " + (f.extended ? "29" : "11") + " bits");
    }
  }
  if (c.tx_deadline_ns <= 0 || c.reopen_backoff_min_ns <= 0 ||
      c.reopen_backoff_max_ns < c.reopen_backoff_min_ns) {
    throw std::invalid_argument("SocketCanBus: tx_deadline_ns and reopen_backoff_min_ns must be > 0 "
                                "and reopen_backoff_max_ns >= reopen_backoff_min_ns");
  }
}

}  // namespace

SocketCanBus::SocketCanBus(SocketCanConfig config, CanSocketOps& ops)
    : config_(std::move(config)), ops_(ops) {
  validate(config_);
  const std::string& name = config_.interface;
  kernel_filters_.reserve(config_.filters.size());
  for (const CanIdFilter& f : config_.filters) {
    can_filter k{};
    // Match the frame format too: EFF must equal the filter's and RTR must be clear (can.rst 4.1.1).
    k.can_id = f.extended ? (f.id | CAN_EFF_FLAG) : f.id;
    k.can_mask = f.mask | CAN_EFF_FLAG | CAN_RTR_FLAG;
    kernel_filters_.push_back(k);
  }
  queue_.resize(config_.tx_queue_capacity);
  backoff_ns_.store(config_.reopen_backoff_min_ns, std::memory_order_relaxed);

  const int idx = ops_.interface_index(name.c_str());
  if (idx < 0) {
    throw std::runtime_error("CAN interface '" + name + "' not found (" + errno_name(-idx) + ")");
  }
  CanLinkInfo link;
  const int lrc = ops_.link_info(name.c_str(), link);
  if (lrc < 0) {
    throw std::runtime_error("CAN interface '" + name + "': cannot read its flags (SIOCGIFFLAGS: " +
                             errno_name(-lrc) + ")");
  }
  if (config_.fd && link.mtu != CANFD_MTU) {
    throw std::runtime_error("CAN interface '" + name + "' has MTU " + std::to_string(link.mtu) +
                             ": not CAN FD capable (ip link set " + name + " mtu 72)");
  }
  const CanSocketOpenResult r = ops_.open(socket_params(idx));
  if (r.fd < 0) {
    if (r.error == EAFNOSUPPORT || r.error == EPROTONOSUPPORT) {
      throw std::runtime_error("CAN interface '" + name + "': the kernel has no raw CAN sockets (" +
                               r.step + ": " + errno_name(r.error) + "; modprobe can-raw)");
    }
    if (std::strcmp(r.step, "bind") == 0 && r.error == ENODEV) {
      throw std::runtime_error("'" + name + "' is not a CAN interface (bind: ENODEV)");
    }
    throw std::runtime_error("CAN interface '" + name + "': " + r.step + " failed (" +
                             errno_name(r.error) + ")");
  }
  fd_ = r.fd;
  if (!link.up) {
    enter_down(ops_.monotonic_ns());
  } else if (!link.running) {
    state_.store(hal::CanErrorState::bus_off, std::memory_order_release);
    next_probe_ns_.store(ops_.monotonic_ns() + config_.reopen_backoff_min_ns, std::memory_order_relaxed);
  }
}

SocketCanBus::~SocketCanBus() { ops_.close(fd_); }

CanSocketParams SocketCanBus::socket_params(int ifindex) const noexcept {
  CanSocketParams p;
  p.interface = config_.interface.c_str();
  p.ifindex = ifindex;
  p.fd_frames = config_.fd;
  p.filters = kernel_filters_.empty() ? nullptr : kernel_filters_.data();
  p.filter_count = kernel_filters_.size();
  p.error_mask = config_.error_frames ? CAN_ERR_MASK : 0U;
  p.timestamps = config_.kernel_timestamps;
  p.rx_overflow_count = true;
  p.receive_own = config_.receive_own_frames;
  p.rcvbuf_bytes = config_.rcvbuf_bytes;
  return p;
}

void SocketCanBus::enter_down(std::int64_t now_ns) noexcept {
  if (state_.exchange(hal::CanErrorState::down, std::memory_order_acq_rel) != hal::CanErrorState::down) {
    bump(down_events_);
    backoff_ns_.store(config_.reopen_backoff_min_ns, std::memory_order_relaxed);
    next_probe_ns_.store(now_ns + config_.reopen_backoff_min_ns, std::memory_order_release);
  }
}

hal::CanErrorState SocketCanBus::try_recover(std::int64_t now_ns) noexcept {
  const hal::CanErrorState st = state_.load(std::memory_order_acquire);
  if (st != hal::CanErrorState::down && st != hal::CanErrorState::bus_off) {
    return st;
  }
  if (now_ns < next_probe_ns_.load(std::memory_order_acquire)) {
    return st;
  }
  if (recovering_.test_and_set(std::memory_order_acquire)) {
    return st;  // the other thread is at it; never wait for it
  }
  bump(link_probes_);
  const char* name = config_.interface.c_str();
  CanLinkInfo link;
  const int idx = ops_.interface_index(name);
  bool usable = idx > 0 && ops_.link_info(name, link) == 0 && link.up && link.running;
  if (usable && st == hal::CanErrorState::down) {
    // A fresh socket (the interface may have been re-created with a new index, and the old one
    // may hold a stale error), swapped in under the descriptor number both threads use.
    const CanSocketOpenResult r = ops_.open(socket_params(idx));
    usable = r.fd >= 0 && ops_.replace(fd_, r.fd) == 0;
    if (usable) {
      bump(reopens_);
      drop_count_reset_.store(true, std::memory_order_release);
    }
  }
  if (usable) {
    hal::CanErrorState expected = st;
    state_.compare_exchange_strong(expected, hal::CanErrorState::active, std::memory_order_acq_rel);
    backoff_ns_.store(config_.reopen_backoff_min_ns, std::memory_order_relaxed);
  } else {
    bump(reopen_failures_);
    const std::int64_t b = std::min(2 * backoff_ns_.load(std::memory_order_relaxed), config_.reopen_backoff_max_ns);
    backoff_ns_.store(b, std::memory_order_relaxed);
    next_probe_ns_.store(now_ns + b, std::memory_order_release);
  }
  recovering_.clear(std::memory_order_release);
  return state_.load(std::memory_order_acquire);
}

SocketCanBus::WriteResult SocketCanBus::write_frame(const canfd_frame& frame, std::size_t size) noexcept {
  const ssize_t n = ops_.send(fd_, &frame, size);
  if (n == static_cast<ssize_t>(size)) {
    return WriteResult::sent;
  }
  if (is_busy_errno(n)) {
    bump(tx_kernel_busy_);
    return WriteResult::busy;
  }
  if (is_down_errno(n)) {
    enter_down(ops_.monotonic_ns());
    return WriteResult::down;
  }
  return WriteResult::failed;
}

bool SocketCanBus::enqueue(const canfd_frame& frame, std::size_t size, std::int64_t deadline_ns) noexcept {
  const std::size_t count = queue_count_.load(std::memory_order_relaxed);
  if (count >= queue_.size()) {
    return false;
  }
  QueuedFrame& q = queue_[(queue_head_ + count) % queue_.size()];
  q.frame = frame;
  q.size = size;
  q.deadline_ns = deadline_ns;
  queue_count_.store(count + 1U, std::memory_order_release);
  bump(tx_queued_);
  return true;
}

void SocketCanBus::flush_queue(std::int64_t now_ns) noexcept {
  std::size_t count = queue_count_.load(std::memory_order_relaxed);
  while (count > 0U) {
    const QueuedFrame& q = queue_[queue_head_];
    bool pop = true;
    if (q.deadline_ns < now_ns) {
      bump(tx_dropped_stale_);
      bump(tx_errors_);
    } else {
      switch (write_frame(q.frame, q.size)) {
        case WriteResult::sent: bump(tx_sent_from_queue_); break;
        case WriteResult::busy:
        case WriteResult::down: pop = false; break;
        case WriteResult::failed: bump(tx_errors_); break;
      }
    }
    if (!pop) {
      break;
    }
    queue_head_ = (queue_head_ + 1U) % queue_.size();
    --count;
    queue_count_.store(count, std::memory_order_release);
  }
}

hal::IoStatus SocketCanBus::send(const hal::CanFrame& f) {
  return send_before(f, saturating_add(ops_.monotonic_ns(), config_.tx_deadline_ns));
}

hal::IoStatus SocketCanBus::send_before(const hal::CanFrame& f, std::int64_t deadline_ns) {
  const std::optional<KernelCanFrame> k = to_kernel_frame(f);
  if (!k) {
    bump(bad_frames_);
    return hal::IoStatus::bad_data;
  }
  if (f.fd && !config_.fd) {
    bump(bad_frames_);
    return hal::IoStatus::unsupported;
  }
  const std::int64_t now = ops_.monotonic_ns();
  hal::CanErrorState st = try_recover(now);
  if (st == hal::CanErrorState::bus_off) {
    bump(tx_errors_);
    return hal::IoStatus::io_error;
  }
  if (st != hal::CanErrorState::down) {
    flush_queue(now);
    st = state_.load(std::memory_order_acquire);
  }
  if (st == hal::CanErrorState::down) {
    // Queued frames age out meanwhile (flush_queue drops them once the bus is back).
    bump(tx_errors_);
    bump(tx_dropped_down_);
    return hal::IoStatus::no_device;
  }
  // Frames keep their order: once one waits in the queue, later ones queue behind it.
  WriteResult w = WriteResult::busy;
  if (queue_count_.load(std::memory_order_relaxed) == 0U) {
    w = write_frame(k->frame, k->size);
  }
  switch (w) {
    case WriteResult::sent:
      bump(tx_frames_);
      return hal::IoStatus::ok;
    case WriteResult::busy:
      if (!enqueue(k->frame, k->size, deadline_ns)) {
        bump(tx_queue_full_);
        return hal::IoStatus::would_block;
      }
      bump(tx_frames_);
      return hal::IoStatus::ok;
    case WriteResult::down:
      bump(tx_errors_);
      bump(tx_dropped_down_);
      return hal::IoStatus::no_device;
    case WriteResult::failed:
      break;
  }
  bump(tx_errors_);
  return hal::IoStatus::io_error;
}

std::size_t SocketCanBus::poll_tx() {
  const std::int64_t now = ops_.monotonic_ns();
  const hal::CanErrorState st = try_recover(now);
  if (st != hal::CanErrorState::down && st != hal::CanErrorState::bus_off) {
    flush_queue(now);
  } else {
    // Not writable: only drop what went stale at the head.
    std::size_t count = queue_count_.load(std::memory_order_relaxed);
    while (count > 0U && queue_[queue_head_].deadline_ns < now) {
      bump(tx_dropped_stale_);
      bump(tx_errors_);
      queue_head_ = (queue_head_ + 1U) % queue_.size();
      --count;
      queue_count_.store(count, std::memory_order_release);
    }
  }
  return queue_count_.load(std::memory_order_relaxed);
}

void SocketCanBus::apply_error_frame(const canfd_frame& k) noexcept {
  can_frame c{};
  std::memcpy(&c, &k, sizeof c);
  const CanErrorFrameInfo info = decode_can_error_frame(c);
  if (info.controller_rx_overflow) {
    bump(controller_rx_overflows_);
    bump(rx_overruns_);
  }
  if (!info.state) {
    return;
  }
  hal::CanErrorState cur = state_.load(std::memory_order_acquire);
  while (cur != hal::CanErrorState::down && cur != *info.state) {
    if (state_.compare_exchange_weak(cur, *info.state, std::memory_order_acq_rel)) {
      if (*info.state == hal::CanErrorState::bus_off) {
        backoff_ns_.store(config_.reopen_backoff_min_ns, std::memory_order_relaxed);
        next_probe_ns_.store(ops_.monotonic_ns() + config_.reopen_backoff_min_ns, std::memory_order_release);
      }
      break;
    }
  }
}

hal::IoStatus SocketCanBus::receive(hal::CanFrame& out, std::int64_t timeout_ns) {
  std::int64_t now = ops_.monotonic_ns();
  const std::int64_t deadline = saturating_add(now, std::max<std::int64_t>(timeout_ns, 0));
  for (;;) {
    hal::CanErrorState st = try_recover(now);
    if (st == hal::CanErrorState::down) {
      if (now >= deadline) {
        bump(rx_errors_);
        return hal::IoStatus::no_device;
      }
      ops_.sleep_until_ns(std::min(deadline, next_probe_ns_.load(std::memory_order_acquire)));
      now = ops_.monotonic_ns();
      continue;
    }
    canfd_frame k{};
    CanRxMeta meta;
    const ssize_t n = ops_.receive(fd_, &k, sizeof k, meta);
    if (n > 0) {
      const std::int64_t mono = ops_.monotonic_ns();
      const std::int64_t real = ops_.realtime_ns();
      if (meta.has_drop_count) {
        if (drop_count_reset_.exchange(false, std::memory_order_acq_rel)) {
          last_drop_count_.store(0U, std::memory_order_relaxed);
        }
        const std::uint32_t last = last_drop_count_.exchange(meta.drop_count, std::memory_order_relaxed);
        bump(rx_overruns_, static_cast<std::uint32_t>(meta.drop_count - last));
      }
      if ((k.can_id & CAN_ERR_FLAG) != 0U && n == static_cast<ssize_t>(CAN_MTU)) {
        bump(error_frames_);
        apply_error_frame(k);
        if (st != hal::CanErrorState::bus_off && state_.load(std::memory_order_acquire) == hal::CanErrorState::bus_off) {
          bump(rx_errors_);
          return hal::IoStatus::io_error;
        }
        now = mono;
        continue;
      }
      const std::optional<hal::CanFrame> f = from_kernel_frame(k, static_cast<std::size_t>(n));
      if (!f) {
        bump(bad_frames_);
        now = mono;
        continue;
      }
      out = *f;
      if (meta.t_realtime_ns >= 0) {
        out.t_ns = meta.t_realtime_ns + (mono - real);
      } else {
        out.t_ns = mono;
        bump(rx_timestamp_missing_);
      }
      bump(rx_frames_);
      return hal::IoStatus::ok;
    }
    if (n == 0 || is_busy_errno(n)) {
      now = ops_.monotonic_ns();
      if (now >= deadline) {
        if (state_.load(std::memory_order_acquire) == hal::CanErrorState::bus_off) {
          bump(rx_errors_);
          return hal::IoStatus::io_error;
        }
        return hal::IoStatus::timeout;
      }
      std::int64_t wake = deadline;
      if (state_.load(std::memory_order_acquire) == hal::CanErrorState::bus_off) {
        wake = std::min(wake, next_probe_ns_.load(std::memory_order_acquire));  // probe the carrier
      }
      const int w = ops_.wait_readable(fd_, std::max<std::int64_t>(wake - now, 0));
      if (w < 0 && w != -EINTR) {
        bump(rx_errors_);
        return hal::IoStatus::io_error;
      }
      now = ops_.monotonic_ns();
      continue;
    }
    if (is_down_errno(n)) {
      enter_down(ops_.monotonic_ns());
      bump(rx_errors_);
      return hal::IoStatus::no_device;
    }
    bump(rx_errors_);
    return hal::IoStatus::io_error;
  }
}

hal::CanErrorState SocketCanBus::error_state() const { return state_.load(std::memory_order_acquire); }

hal::CanStats SocketCanBus::stats() const { return detailed_stats().hal; }

SocketCanStats SocketCanBus::detailed_stats() const {
  const auto ld = [](const Counter& c) { return c.load(std::memory_order_relaxed); };
  SocketCanStats s;
  s.hal.tx_frames = ld(tx_frames_);
  s.hal.rx_frames = ld(rx_frames_);
  s.hal.tx_errors = ld(tx_errors_);
  s.hal.tx_queue_full = ld(tx_queue_full_);
  s.hal.rx_errors = ld(rx_errors_);
  s.hal.rx_overruns = ld(rx_overruns_);
  s.hal.bad_frames = ld(bad_frames_);
  s.tx_kernel_busy = ld(tx_kernel_busy_);
  s.tx_queued = ld(tx_queued_);
  s.tx_sent_from_queue = ld(tx_sent_from_queue_);
  s.tx_dropped_stale = ld(tx_dropped_stale_);
  s.tx_dropped_down = ld(tx_dropped_down_);
  s.error_frames = ld(error_frames_);
  s.controller_rx_overflows = ld(controller_rx_overflows_);
  s.rx_timestamp_missing = ld(rx_timestamp_missing_);
  s.down_events = ld(down_events_);
  s.link_probes = ld(link_probes_);
  s.reopens = ld(reopens_);
  s.reopen_failures = ld(reopen_failures_);
  return s;
}

std::size_t SocketCanBus::tx_pending() const noexcept { return queue_count_.load(std::memory_order_acquire); }

}  // namespace vio::drivers
