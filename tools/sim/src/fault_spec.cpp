#include "vio/tools/sim/fault_spec.hpp"

#include <charconv>
#include <cmath>
#include <stdexcept>
#include <string>
#include <system_error>

namespace vio::tools {
namespace {

constexpr std::string_view kKeys = "drop, dark, black, saturate, freeze, imu_gap, jitter_ms, dup_ts, ooo_ts, jump_ts, imu_saturate, imu_stuck, cam_gap, cam_time_offset_ms";

[[noreturn]] void fail(std::string_view item, const std::string& problem, std::string_view expected) {
  throw std::invalid_argument("--faults: '" + std::string(item) + "': " + problem + "; expected " + std::string(expected));
}

bool parse_number(std::string_view text, double& out) {
  if (text.empty()) return false;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, out);
  return ec == std::errc() && ptr == end && std::isfinite(out);
}

double parse_fraction(std::string_view item, std::string_view value) {
  double f = 0.0;
  if (!parse_number(value, f) || f < 0.0 || f > 1.0) fail(item, "bad value", "a fraction in [0, 1], e.g. 0.1");
  return f;
}

TimeRange parse_range(std::string_view item, std::string_view value) {
  constexpr std::string_view form = "a time range A-B in seconds from the start with 0 <= A <= B, e.g. 30-35.5";
  const std::size_t dash = value.find('-');
  if (dash == std::string_view::npos) fail(item, "no '-' in the range", form);
  TimeRange r;
  if (!parse_number(value.substr(0, dash), r.begin_s) || !parse_number(value.substr(dash + 1), r.end_s)) {
    fail(item, "bad number in the range", form);
  }
  if (r.begin_s < 0.0 || r.end_s < r.begin_s) fail(item, "empty or negative range", form);
  return r;
}

}  // namespace

bool FaultSpec::empty() const {
  return drop == 0.0 && dark.empty() && black.empty() && saturate.empty() && freeze.empty() && imu_gap.empty() &&
         imu_saturate.empty() && imu_stuck.empty() && cam_gap.empty() && jitter_ms == 0.0 && cam_time_offset_ms == 0.0 && !has_timestamp_faults();
}

bool in_any(const std::vector<TimeRange>& ranges, double t_s) {
  for (const TimeRange& r : ranges) {
    if (r.contains(t_s)) return true;
  }
  return false;
}

FaultSpec parse_fault_spec(std::string_view spec) {
  FaultSpec f;
  std::size_t pos = 0;
  while (pos <= spec.size()) {
    const std::size_t comma = spec.find(',', pos);
    const std::string_view item = spec.substr(pos, comma == std::string_view::npos ? std::string_view::npos : comma - pos);
    pos = (comma == std::string_view::npos) ? spec.size() + 1 : comma + 1;
    if (item.empty()) {
      if (spec.empty()) break;
      fail(item, "empty item", "a comma-separated list of key=value");
    }
    const std::size_t eq = item.find('=');
    if (eq == std::string_view::npos) fail(item, "no '='", "key=value with key one of " + std::string(kKeys));
    const std::string_view key = item.substr(0, eq), value = item.substr(eq + 1);
    if (key == "drop") {
      f.drop = parse_fraction(item, value);
    } else if (key == "dup_ts") {
      f.dup_ts = parse_fraction(item, value);
    } else if (key == "ooo_ts") {
      f.ooo_ts = parse_fraction(item, value);
    } else if (key == "jump_ts") {
      f.jump_ts = parse_fraction(item, value);
    } else if (key == "jitter_ms") {
      if (!parse_number(value, f.jitter_ms) || f.jitter_ms < 0.0) fail(item, "bad value", "a non-negative number of milliseconds, e.g. 2");
    } else if (key == "cam_time_offset_ms") {
      // Beyond a second it is no longer an offset but a broken clock.
      if (!parse_number(value, f.cam_time_offset_ms) || std::abs(f.cam_time_offset_ms) > 1000.0) {
        fail(item, "bad value", "a number of milliseconds in [-1000, 1000], e.g. 20 or -5");
      }
    } else if (key == "cam_gap") {
      f.cam_gap.push_back(parse_range(item, value));
    } else if (key == "dark") {
      f.dark.push_back(parse_range(item, value));
    } else if (key == "black") {
      f.black.push_back(parse_range(item, value));
    } else if (key == "saturate") {
      f.saturate.push_back(parse_range(item, value));
    } else if (key == "freeze") {
      f.freeze.push_back(parse_range(item, value));
    } else if (key == "imu_gap") {
      f.imu_gap.push_back(parse_range(item, value));
    } else if (key == "imu_saturate") {
      f.imu_saturate.push_back(parse_range(item, value));
    } else if (key == "imu_stuck") {
      f.imu_stuck.push_back(parse_range(item, value));
    } else {
      fail(item, "unknown key '" + std::string(key) + "'", "one of " + std::string(kKeys));
    }
  }
  return f;
}

}  // namespace vio::tools
