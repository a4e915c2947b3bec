#pragma once
// Frame timestamps from V4L2 buffers, moved to the middle of the exposure (what hal::FrameInfo::
// t_ns means and what the estimator pairs with IMU samples).
//
// V4L2 spec, "struct v4l2_buffer", buffer flags:
//  - V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC: the timestamp is CLOCK_MONOTONIC (the only clock accepted;
//    _UNKNOWN and _COPY stamps cannot be paired with IMU samples);
//  - V4L2_BUF_FLAG_TSTAMP_SRC_SOE: taken at the start of exposure of the frame;
//    V4L2_BUF_FLAG_TSTAMP_SRC_EOF (value 0, the default): taken when the last pixel was received.
//
// Timing model (first row starts exposing at t_soe; exposure E; readout R = first to last row):
//  - global shutter: every row exposes over [t_soe, t_soe + E], then the frame is read out:
//    t_eof = t_soe + E + R, mid-exposure = t_soe + E/2;
//  - rolling shutter: row r starts at t_soe + r/H * R, the last row ends at t_soe + R + E = t_eof;
//    the mid-exposure of the middle row, the frame's reference instant, is t_soe + R/2 + E/2.
// Unknown R (0) leaves an error of R (global) or R/2 (rolling) on EOF stamps; calibrate it (the
// sensor's line time * rows, or Kalibr's camera-IMU time offset) and configure it.
#include <cstdint>

namespace vio::drivers {

enum class TimestampSource : std::uint8_t { start_of_exposure, end_of_frame };

struct BufferClock {
  bool monotonic = false;  // V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC
  TimestampSource source = TimestampSource::end_of_frame;
};

// Reads the timestamp type and source bits of v4l2_buffer::flags.
[[nodiscard]] BufferClock buffer_clock(std::uint32_t flags) noexcept;
[[nodiscard]] const char* timestamp_source_name(TimestampSource s) noexcept;  // "SOE" / "EOF"

struct ExposureTiming {
  std::int64_t exposure_ns = 0;  // E; negative values are treated as 0
  std::int64_t readout_ns = 0;   // R; 0 when unknown
  bool rolling_shutter = false;
};

// Mid-exposure instant of a frame stamped t_buffer_ns at `source`.
[[nodiscard]] std::int64_t mid_exposure_t_ns(std::int64_t t_buffer_ns, TimestampSource source,
                                             const ExposureTiming& timing) noexcept;

// struct timeval of v4l2_buffer::timestamp to ns (the kernel fills it from a ktime_t).
[[nodiscard]] constexpr std::int64_t ns_from_timeval(std::int64_t tv_sec, std::int64_t tv_usec) noexcept {
  return tv_sec * 1'000'000'000 + tv_usec * 1'000;
}

}  // namespace vio::drivers
