#include "vio/drivers/gpiod/gpiod_output.hpp"

#include <gpiod.h>

#include <cerrno>
#include <utility>

#include "gpiod_chip.hpp"
#include "vio/rt/clock.hpp"

namespace vio::drivers {

GpiodOutput::GpiodOutput(GpiodOutputConfig config) : config_(std::move(config)) {
  chip_ = gpiod_detail::open_chip(config_.chip);
  chip_name_ = ::gpiod_chip_name(chip_);
  try {
    line_ = gpiod_detail::get_line(chip_, config_.line);
    int flags = config_.active_low ? GPIOD_LINE_REQUEST_FLAG_ACTIVE_LOW : 0;
    if (config_.open_drain) {
      flags |= GPIOD_LINE_REQUEST_FLAG_OPEN_DRAIN;
    }
    if (::gpiod_line_request_output_flags(line_, config_.consumer.c_str(), flags, config_.initial_level ? 1 : 0) !=
        0) {
      gpiod_detail::throw_request_failed(chip_, line_, config_.line, errno, "output");
    }
  } catch (...) {
    ::gpiod_chip_close(chip_);
    throw;
  }
}

GpiodOutput::~GpiodOutput() { ::gpiod_chip_close(chip_); }

hal::IoStatus GpiodOutput::set(bool level, std::int64_t* t_ns_out) {
  const std::int64_t t0 = rt::monotonic_now_ns();
  const int rc = ::gpiod_line_set_value(line_, level ? 1 : 0);
  const std::int64_t t1 = rt::monotonic_now_ns();
  if (rc != 0) {
    const int e = errno;
    write_errors_.fetch_add(1, std::memory_order_relaxed);
    return e == ENODEV || e == ENXIO ? hal::IoStatus::no_device : hal::IoStatus::io_error;
  }
  writes_.fetch_add(1, std::memory_order_relaxed);
  last_write_ns_.store(t1 - t0, std::memory_order_relaxed);
  if (t1 - t0 > max_write_ns_.load(std::memory_order_relaxed)) {
    max_write_ns_.store(t1 - t0, std::memory_order_relaxed);
  }
  if (t_ns_out != nullptr) {
    *t_ns_out = t1;
  }
  return hal::IoStatus::ok;
}

GpiodOutputStats GpiodOutput::stats() const {
  GpiodOutputStats s;
  s.writes = writes_.load(std::memory_order_relaxed);
  s.write_errors = write_errors_.load(std::memory_order_relaxed);
  s.last_write_duration_ns = last_write_ns_.load(std::memory_order_relaxed);
  s.max_write_duration_ns = max_write_ns_.load(std::memory_order_relaxed);
  return s;
}

}  // namespace vio::drivers
