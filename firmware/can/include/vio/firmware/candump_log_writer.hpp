#pragma once
// CandumpLogWriter: CAN frames -> a log in the format of can-utils' `candump -l`, which canplayer,
// log2asc and python-can's CanutilsLogReader read:
//   (1436509052.249713) vcan0 301#0011223344556677      classic, 11-bit id as 3 hex digits
//   (1436509052.249713) vcan0 12345678#00               29-bit id as 8 hex digits
//   (1436509052.249713) vcan0 310##1001122...           CAN FD: "##", one hex digit of flags
//                                                       (0x1 BRS, 0x2 ESI), then the data
// (can-utils lib.c sprint_canframe(); candump.c prints "(%010ld.%06ld) %s %s\n", upper-case hex.)
//
// write() formats into a buffer inside the object and hands it to stdio, whose buffer is also
// set up by the constructor: no allocation per frame. It does file I/O, so a real-time thread
// hands frames to CandumpLogBus (a ring and a writer thread) instead of calling this directly.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "vio/hal/can_bus.hpp"

namespace vio::firmware {

class CandumpLogWriter {
 public:
  // Longest line: "(" 10+ digits "." 6 ") " iface " " 8 "##" 1 + 128 hex + "\n".
  static constexpr std::size_t max_iface_len = 15;  // IFNAMSIZ - 1
  static constexpr std::size_t max_line_len = 2 + 20 + 1 + 6 + 2 + max_iface_len + 1 + 8 + 3 + 128 + 1;

  // Creates (truncates) the file. Throws std::runtime_error naming the file and the reason, or
  // std::invalid_argument for an interface name that is empty, longer than 15 characters or holds
  // white space.
  explicit CandumpLogWriter(const std::string& path, std::string_view iface = "vcan0");
  ~CandumpLogWriter();
  CandumpLogWriter(const CandumpLogWriter&) = delete;
  CandumpLogWriter& operator=(const CandumpLogWriter&) = delete;

  // Appends one line stamped t_ns (ns on the log's time base; negative counts as 0). False when
  // the frame fails hal::is_valid_can_frame() (nothing written) or the write failed.
  bool write(const hal::CanFrame& f, std::int64_t t_ns) noexcept;
  bool flush() noexcept;  // false on a write error (e.g. disk full)
  [[nodiscard]] std::uint64_t lines() const noexcept { return lines_; }
  [[nodiscard]] const std::string& path() const noexcept { return path_; }

  // The line for f without a trailing newline into out; returns its length, 0 for an invalid
  // frame or an out that is too small.
  static std::size_t format_line(const hal::CanFrame& f, std::int64_t t_ns, std::string_view iface,
                                 std::span<char> out) noexcept;

 private:
  std::string path_;
  std::string iface_;
  std::FILE* file_ = nullptr;
  std::unique_ptr<char[]> stdio_buffer_;
  char line_[max_line_len + 1] = {};
  std::uint64_t lines_ = 0;
};

}  // namespace vio::firmware
