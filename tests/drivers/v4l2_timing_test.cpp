// Timestamp and frame-counter rules of the V4L2 camera (frame_timestamp.hpp, sequence_tracker.hpp).
#include <gtest/gtest.h>
#include <linux/videodev2.h>

#include "vio/drivers/v4l2/frame_timestamp.hpp"
#include "vio/drivers/v4l2/sequence_tracker.hpp"

namespace vio::drivers {
namespace {

TEST(V4l2BufferClock, ReadsTypeAndSourceBits) {
  BufferClock c = buffer_clock(V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | V4L2_BUF_FLAG_TSTAMP_SRC_SOE |
                               V4L2_BUF_FLAG_DONE);
  EXPECT_TRUE(c.monotonic);
  EXPECT_EQ(c.source, TimestampSource::start_of_exposure);
  c = buffer_clock(V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC);
  EXPECT_TRUE(c.monotonic);
  EXPECT_EQ(c.source, TimestampSource::end_of_frame) << "EOF is the zero value";
  EXPECT_FALSE(buffer_clock(V4L2_BUF_FLAG_TIMESTAMP_COPY).monotonic);
  EXPECT_FALSE(buffer_clock(V4L2_BUF_FLAG_TIMESTAMP_UNKNOWN).monotonic);
  EXPECT_FALSE(buffer_clock(V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | V4L2_BUF_FLAG_TIMESTAMP_COPY).monotonic);
  EXPECT_STREQ(timestamp_source_name(TimestampSource::end_of_frame), "EOF");
}

TEST(V4l2MidExposure, StartOfExposureStamps) {
  const ExposureTiming global{10'000'000, 20'000'000, false};
  EXPECT_EQ(mid_exposure_t_ns(1'000'000'000, TimestampSource::start_of_exposure, global), 1'005'000'000);
  const ExposureTiming rolling{10'000'000, 20'000'000, true};
  EXPECT_EQ(mid_exposure_t_ns(1'000'000'000, TimestampSource::start_of_exposure, rolling), 1'015'000'000);
}

TEST(V4l2MidExposure, EndOfFrameStamps) {
  // t_eof = t_soe + E + R: with E 10 ms, R 20 ms, t_soe = t_eof - 30 ms.
  const ExposureTiming global{10'000'000, 20'000'000, false};
  EXPECT_EQ(mid_exposure_t_ns(1'000'000'000, TimestampSource::end_of_frame, global), 975'000'000);
  const ExposureTiming rolling{10'000'000, 20'000'000, true};
  EXPECT_EQ(mid_exposure_t_ns(1'000'000'000, TimestampSource::end_of_frame, rolling), 985'000'000);
  const ExposureTiming unknown_readout{4'000'000, 0, false};
  EXPECT_EQ(mid_exposure_t_ns(1'000'000'000, TimestampSource::end_of_frame, unknown_readout), 998'000'000);
  const ExposureTiming negative{-5, -7, true};
  EXPECT_EQ(mid_exposure_t_ns(123, TimestampSource::end_of_frame, negative), 123) << "negatives as 0";
}

TEST(V4l2MidExposure, BothSourcesAgreeOnTheSameFrame) {
  const ExposureTiming t{7'000'000, 12'000'000, true};
  const std::int64_t soe = 5'000'000'000;
  const std::int64_t eof = soe + t.exposure_ns + t.readout_ns;
  EXPECT_EQ(mid_exposure_t_ns(soe, TimestampSource::start_of_exposure, t),
            mid_exposure_t_ns(eof, TimestampSource::end_of_frame, t));
}

TEST(V4l2Timeval, Converts) { EXPECT_EQ(ns_from_timeval(4, 438964), 4'438'964'000); }

TEST(V4l2SequenceTracker, CountsGaps) {
  SequenceTracker s;
  EXPECT_EQ(s.next(10), 0U);
  EXPECT_EQ(s.seq64(), 10U);
  EXPECT_EQ(s.next(11), 0U);
  EXPECT_EQ(s.next(15), 3U);
  EXPECT_EQ(s.seq64(), 15U);
  EXPECT_EQ(s.next(16), 0U);
}

TEST(V4l2SequenceTracker, WrapsAt32Bits) {
  SequenceTracker s;
  EXPECT_EQ(s.next(0xFFFFFFFEU), 0U);
  EXPECT_EQ(s.next(0xFFFFFFFFU), 0U);
  EXPECT_EQ(s.next(1U), 1U) << "0 was dropped across the wrap";
  EXPECT_EQ(s.seq64(), 0x100000001ULL);
}

TEST(V4l2SequenceTracker, RepeatsAndBackwardStepsAreNotDrops) {
  SequenceTracker s;
  (void)s.next(100);
  EXPECT_EQ(s.next(100), 0U);
  EXPECT_EQ(s.seq64(), 101U);
  EXPECT_EQ(s.next(50), 0U);
  EXPECT_EQ(s.seq64(), 102U);
}

TEST(V4l2SequenceTracker, ContinuesAcrossStreamRestarts) {
  SequenceTracker s;
  (void)s.next(0);
  (void)s.next(1);
  (void)s.next(2);
  s.restart();
  EXPECT_EQ(s.next(0), 0U) << "the kernel restarts at 0: no gap is known";
  EXPECT_EQ(s.seq64(), 3U);
  EXPECT_EQ(s.next(2), 1U);
  EXPECT_EQ(s.seq64(), 5U);
}

}  // namespace
}  // namespace vio::drivers
