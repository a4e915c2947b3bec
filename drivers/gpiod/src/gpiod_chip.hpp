#pragma once
// Internal: opening a chip and requesting a line with errors that name the chip and the line.
#include <gpiod.h>

#include <cstdint>
#include <string>

namespace vio::drivers::gpiod_detail {

std::string errno_name(int e);

// Opens by path ("/dev/gpiochip0"), name ("gpiochip0") or label, in that order of preference.
// Throws std::runtime_error "GPIO chip '<spec>' not found (ENOENT)" and the like.
gpiod_chip* open_chip(const std::string& spec);

// The line at offset; throws when the chip has no such line.
gpiod_line* get_line(gpiod_chip* chip, std::uint32_t offset);

// After a failed gpiod_line_request*: throws with the reason, the holder's name for EBUSY.
[[noreturn]] void throw_request_failed(gpiod_chip* chip, gpiod_line* line, std::uint32_t offset, int err,
                                       const char* what);

// Refuses kernels older than 5.7, whose v1 line events carry CLOCK_REALTIME stamps.
void require_monotonic_event_clock();

}  // namespace vio::drivers::gpiod_detail
