#include "vio/drivers/gpiod/gpiod_edges.hpp"

#include <gpiod.h>
#include <poll.h>

#include <algorithm>
#include <cerrno>
#include <limits>
#include <stdexcept>
#include <utility>

#include "gpiod_chip.hpp"
#include "vio/rt/clock.hpp"

namespace vio::drivers {
namespace {

int request_flags(const GpiodEdgesConfig& c) noexcept {
  int f = c.active_low ? GPIOD_LINE_REQUEST_FLAG_ACTIVE_LOW : 0;
  switch (c.bias) {
    case GpioBias::as_is: break;
    case GpioBias::disabled: f |= GPIOD_LINE_REQUEST_FLAG_BIAS_DISABLE; break;
    case GpioBias::pull_up: f |= GPIOD_LINE_REQUEST_FLAG_BIAS_PULL_UP; break;
    case GpioBias::pull_down: f |= GPIOD_LINE_REQUEST_FLAG_BIAS_PULL_DOWN; break;
  }
  return f;
}

bool is_gone_errno(int e) noexcept { return e == ENODEV || e == ENXIO || e == EBADF; }

}  // namespace

GpiodEdges::GpiodEdges(GpiodEdgesConfig config) : config_(std::move(config)) {
  if (config_.lines.empty() || config_.lines.size() > 64) {
    throw std::invalid_argument("GpiodEdges: " + std::to_string(config_.lines.size()) + " lines on chip '" +
                                config_.chip + "', expected 1 to 64");
  }
  for (std::size_t i = 0; i < config_.lines.size(); ++i) {
    if (std::count(config_.lines.begin(), config_.lines.end(), config_.lines[i]) > 1) {
      throw std::invalid_argument("GpiodEdges: line " + std::to_string(config_.lines[i]) + " of chip '" +
                                  config_.chip + "' listed twice");
    }
  }
  gpiod_detail::require_monotonic_event_clock();
  chip_ = gpiod_detail::open_chip(config_.chip);
  chip_name_ = ::gpiod_chip_name(chip_);
  chip_label_ = ::gpiod_chip_label(chip_);
  lines_.resize(config_.lines.size());
  pfds_.resize(config_.lines.size());
  pfd_line_.resize(config_.lines.size());
  try {
    for (std::size_t i = 0; i < lines_.size(); ++i) {
      Line& l = lines_[i];
      l.offset = config_.lines[i];
      l.line = gpiod_detail::get_line(chip_, l.offset);
      const int flags = request_flags(config_);
      int rc = -1;
      switch (config_.edges) {
        case GpioEdgeKind::rising:
          rc = ::gpiod_line_request_rising_edge_events_flags(l.line, config_.consumer.c_str(), flags);
          break;
        case GpioEdgeKind::falling:
          rc = ::gpiod_line_request_falling_edge_events_flags(l.line, config_.consumer.c_str(), flags);
          break;
        case GpioEdgeKind::both:
          rc = ::gpiod_line_request_both_edges_events_flags(l.line, config_.consumer.c_str(), flags);
          break;
      }
      if (rc != 0) {
        gpiod_detail::throw_request_failed(chip_, l.line, l.offset, errno, "edge-event");
      }
      l.fd = ::gpiod_line_event_get_fd(l.line);
    }
  } catch (...) {
    ::gpiod_chip_close(chip_);  // releases the lines requested so far
    throw;
  }
}

GpiodEdges::~GpiodEdges() { ::gpiod_chip_close(chip_); }

hal::IoStatus GpiodEdges::read_line(Line& l) noexcept {
  std::array<gpiod_line_event, kKernelFifo> ev{};
  const int n = ::gpiod_line_event_read_multiple(l.line, ev.data(), static_cast<unsigned int>(ev.size()));
  if (n < 0) {
    const int e = errno;
    if (e == EAGAIN || e == EINTR) {
      return hal::IoStatus::timeout;
    }
    read_errors_.fetch_add(1, std::memory_order_relaxed);
    if (is_gone_errno(e)) {
      gone_ = true;
      return hal::IoStatus::no_device;
    }
    return hal::IoStatus::io_error;
  }
  if (static_cast<std::size_t>(n) == kKernelFifo) {
    fifo_full_reads_.fetch_add(1, std::memory_order_relaxed);
  }
  for (int k = 0; k < n; ++k) {
    Pending& p = l.buf[(l.head + l.count) % kKernelFifo];
    p.t_ns = rt::ns_from_timespec(ev[static_cast<std::size_t>(k)].ts);
    p.rising = ev[static_cast<std::size_t>(k)].event_type == GPIOD_LINE_EVENT_RISING_EDGE;
    ++l.count;
  }
  return hal::IoStatus::ok;
}

bool GpiodEdges::refill(hal::IoStatus& err) noexcept {
  nfds_t n = 0;
  for (std::size_t i = 0; i < lines_.size(); ++i) {
    if (lines_[i].count == 0) {
      pfds_[n] = pollfd{lines_[i].fd, POLLIN, 0};
      pfd_line_[n] = i;
      ++n;
    }
  }
  if (n == 0) {
    return true;
  }
  const int rc = ::poll(pfds_.data(), n, 0);
  if (rc <= 0) {
    return true;
  }
  for (nfds_t k = 0; k < n; ++k) {
    if ((pfds_[k].revents & (POLLIN | POLLERR | POLLHUP)) != 0) {
      const hal::IoStatus s = read_line(lines_[pfd_line_[k]]);
      if (s == hal::IoStatus::no_device || s == hal::IoStatus::io_error) {
        err = s;
        return false;
      }
    }
  }
  return true;
}

hal::IoStatus GpiodEdges::wait(hal::GpioEdge& out, std::int64_t timeout_ns) {
  if (gone_) {
    return hal::IoStatus::no_device;
  }
  const std::int64_t deadline = timeout_ns > 0 ? rt::monotonic_now_ns() + timeout_ns : 0;
  for (;;) {
    hal::IoStatus err = hal::IoStatus::ok;
    if (!refill(err)) {
      return err;
    }
    // Oldest buffered edge over the lines. Lines with an empty buffer were just polled, so no
    // older event can be waiting in the kernel for them.
    Line* best = nullptr;
    for (Line& l : lines_) {
      if (l.count > 0 && (best == nullptr || l.buf[l.head].t_ns < best->buf[best->head].t_ns)) {
        best = &l;
      }
    }
    if (best != nullptr) {
      const Pending p = best->buf[best->head];
      best->head = (best->head + 1) % kKernelFifo;
      --best->count;
      if (config_.edges == GpioEdgeKind::both && best->have_last && best->last_rising == p.rising) {
        // An edge of the other direction must have come between: lost to a full FIFO.
        direction_repeats_.fetch_add(1, std::memory_order_relaxed);
        dropped_.fetch_add(1, std::memory_order_relaxed);
        ++next_seq_;
      }
      best->have_last = true;
      best->last_rising = p.rising;
      out.t_ns = p.t_ns;
      out.rising = p.rising;
      out.line = best->offset;
      out.seq = next_seq_++;
      edges_.fetch_add(1, std::memory_order_relaxed);
      return hal::IoStatus::ok;
    }
    std::int64_t left_ns = 0;
    if (timeout_ns > 0) {
      left_ns = deadline - rt::monotonic_now_ns();
      if (left_ns <= 0) {
        return hal::IoStatus::timeout;
      }
    } else {
      return hal::IoStatus::timeout;
    }
    for (std::size_t i = 0; i < lines_.size(); ++i) {
      pfds_[i] = pollfd{lines_[i].fd, POLLIN, 0};
    }
    const timespec ts = rt::timespec_from_ns(left_ns);
    const int rc = ::ppoll(pfds_.data(), static_cast<nfds_t>(pfds_.size()), &ts, nullptr);
    if (rc < 0 && errno != EINTR) {
      read_errors_.fetch_add(1, std::memory_order_relaxed);
      return hal::IoStatus::io_error;
    }
    // Readable or not, loop: refill() reads what is there, the deadline ends the wait.
  }
}

hal::GpioEdgesStats GpiodEdges::stats() const { return detailed_stats().hal; }

GpiodEdgesStats GpiodEdges::detailed_stats() const {
  GpiodEdgesStats s;
  s.hal.edges = edges_.load(std::memory_order_relaxed);
  s.hal.dropped = dropped_.load(std::memory_order_relaxed);
  s.hal.read_errors = read_errors_.load(std::memory_order_relaxed);
  s.fifo_full_reads = fifo_full_reads_.load(std::memory_order_relaxed);
  s.direction_repeats = direction_repeats_.load(std::memory_order_relaxed);
  return s;
}

}  // namespace vio::drivers
