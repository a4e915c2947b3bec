#include "gpiod_chip.hpp"

#include <sys/utsname.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace vio::drivers::gpiod_detail {

std::string errno_name(int e) {
  const char* n = ::strerrorname_np(e);
  return n != nullptr ? std::string(n) : "errno " + std::to_string(e);
}

gpiod_chip* open_chip(const std::string& spec) {
  if (spec.empty()) {
    throw std::invalid_argument("GPIO chip: empty name (expected gpiochipN, /dev/gpiochipN or a label)");
  }
  gpiod_chip* chip = nullptr;
  int err = 0;
  if (spec.front() == '/') {
    chip = ::gpiod_chip_open(spec.c_str());
    err = errno;
  } else {
    if (spec.rfind("gpiochip", 0) == 0) {
      chip = ::gpiod_chip_open_by_name(spec.c_str());
      err = errno;
    }
    if (chip == nullptr) {
      const int by_name_err = err;
      chip = ::gpiod_chip_open_by_label(spec.c_str());
      err = chip == nullptr && by_name_err != 0 && by_name_err != ENOENT ? by_name_err : errno;
    }
  }
  if (chip == nullptr) {
    throw std::runtime_error("GPIO chip '" + spec + "' not found or not openable (" + errno_name(err) +
                             (err == EACCES ? "; add the user to group gpio" : "") + ")");
  }
  return chip;
}

gpiod_line* get_line(gpiod_chip* chip, std::uint32_t offset) {
  const unsigned int n = ::gpiod_chip_num_lines(chip);
  if (offset >= n) {
    throw std::runtime_error("GPIO " + std::string(::gpiod_chip_name(chip)) + " has " + std::to_string(n) +
                             " lines: no line " + std::to_string(offset));
  }
  gpiod_line* line = ::gpiod_chip_get_line(chip, offset);
  if (line == nullptr) {
    throw std::runtime_error("GPIO " + std::string(::gpiod_chip_name(chip)) + " line " +
                             std::to_string(offset) + ": cannot read its info (" + errno_name(errno) + ")");
  }
  return line;
}

void throw_request_failed(gpiod_chip* chip, gpiod_line* line, std::uint32_t offset, int err, const char* what) {
  std::string msg = "GPIO " + std::string(::gpiod_chip_name(chip)) + " line " + std::to_string(offset) + ": " +
                    what + " request failed";
  if (err == EBUSY) {
    (void)::gpiod_line_update(line);
    const char* holder = ::gpiod_line_consumer(line);
    msg += ": busy, held by '" + std::string(holder != nullptr ? holder : "?") + "'";
  }
  msg += " (" + errno_name(err) + ")";
  throw std::runtime_error(msg);
}

void require_monotonic_event_clock() {
  utsname u{};
  if (::uname(&u) != 0) {
    return;  // cannot tell; 5.7 is from 2020 and every supported board runs newer
  }
  int major = 0;
  int minor = 0;
  if (std::sscanf(u.release, "%d.%d", &major, &minor) == 2 && (major < 5 || (major == 5 && minor < 7))) {
    throw std::runtime_error("GPIO line events: kernel " + std::string(u.release) +
                             " stamps v1 events with CLOCK_REALTIME (CLOCK_MONOTONIC since 5.7); refusing");
  }
}

}  // namespace vio::drivers::gpiod_detail
