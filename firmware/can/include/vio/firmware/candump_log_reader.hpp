#pragma once
// CandumpLogReader: a `candump -l` log (the format CandumpLogWriter writes, can-utils candump.c /
// lib.c) read into frames, for `vio-firmware --can-in` (frames received in a replay):
//   (1700000000.123456) can0 320#0105        classic: 3 hex digits = 11-bit id, 8 = 29-bit id
//   (1700000000.123456) can0 310##1<data>    CAN FD: a flags digit (1 BRS, 2 ESI) after "##"
// The time stamp is seconds with any number of fraction digits (at most 9 count); it becomes the
// frame's t_ns. Blank lines are skipped; remote-request frames (`123#R`) and error frames (29-bit
// field with CAN_ERR_FLAG 0x20000000) carry no data for anyone and are skipped, counted in
// CandumpLog::skipped. Time stamps must not decrease (a log is in reception order).
//
// Offline (start-up) code: reads the whole file, allocates, throws CandumpLogError whose message is
// "<file>:<line>: <what was found>; expected <what>".
#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "vio/hal/can_bus.hpp"

namespace vio::firmware {

class CandumpLogError : public std::runtime_error {
 public:
  explicit CandumpLogError(const std::string& message) : std::runtime_error(message) {}
};

struct CandumpLog {
  std::vector<hal::CanFrame> frames;  // in file order, t_ns = the line's time stamp in ns
  std::size_t skipped = 0;            // remote-request and error frames
};

// file_name is used in messages only.
CandumpLog parse_candump_log(std::string_view text, std::string_view file_name);
// Reads and parses path (CandumpLogError also when it cannot be read).
CandumpLog read_candump_log(const std::string& path);

}  // namespace vio::firmware
