#include "vio/drivers/v4l2/frame_timestamp.hpp"

#include <linux/videodev2.h>

namespace vio::drivers {

BufferClock buffer_clock(std::uint32_t flags) noexcept {
  BufferClock c;
  c.monotonic = (flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) == V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC;
  c.source = (flags & V4L2_BUF_FLAG_TSTAMP_SRC_MASK) == V4L2_BUF_FLAG_TSTAMP_SRC_SOE
                 ? TimestampSource::start_of_exposure
                 : TimestampSource::end_of_frame;
  return c;
}

const char* timestamp_source_name(TimestampSource s) noexcept {
  return s == TimestampSource::start_of_exposure ? "SOE" : "EOF";
}

std::int64_t mid_exposure_t_ns(std::int64_t t_buffer_ns, TimestampSource source,
                               const ExposureTiming& timing) noexcept {
  const std::int64_t e = timing.exposure_ns > 0 ? timing.exposure_ns : 0;
  const std::int64_t r = timing.readout_ns > 0 ? timing.readout_ns : 0;
  // Start of exposure of the first row (frame_timestamp.hpp: t_eof = t_soe + E + R for both
  // shutters), then the middle of the exposure (of the middle row for a rolling shutter).
  const std::int64_t t_soe = source == TimestampSource::start_of_exposure ? t_buffer_ns : t_buffer_ns - e - r;
  return t_soe + e / 2 + (timing.rolling_shutter ? r / 2 : 0);
}

}  // namespace vio::drivers
