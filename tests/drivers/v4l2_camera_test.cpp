// V4l2Camera against a scripted device (v4l2_fake_device.hpp): negotiation and its error messages,
// zero-copy buffer cycling, timestamps, dropped frames, conversion, controls, and the unplug /
// EIO -> reopen with back-off logic. The same driver against the real vivid driver: tests/hil/.
#include <gtest/gtest.h>
#include <linux/videodev2.h>

#include <memory>
#include <set>
#include <stdexcept>
#include <string>

#include "v4l2_fake_device.hpp"
#include "vio/drivers/v4l2/v4l2_camera.hpp"

namespace vio::drivers {
namespace {

constexpr std::int64_t ms = 1'000'000;
using test::FakeV4l2Device;

V4l2CameraConfig small(hal::PixelFormat f = hal::PixelFormat::grey8) {
  V4l2CameraConfig c;
  c.device = "video3";
  c.width = 64;
  c.height = 48;
  c.format = f;
  c.fps = 30.0;
  c.buffer_count = 4;
  c.reopen_backoff_min_ns = 10 * ms;
  c.reopen_backoff_max_ns = 80 * ms;
  return c;
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

class V4l2CameraTest : public ::testing::Test {
 protected:
  std::unique_ptr<FakeV4l2Device> dev = std::make_unique<FakeV4l2Device>();
  void free_running(std::int64_t period_ns = 33 * ms) {
    dev->period_ns = period_ns;
    dev->next_frame_ns = dev->mono_ns + period_ns;
  }
};

TEST_F(V4l2CameraTest, ConfigErrorsNameTheField) {
  auto expect_bad = [](V4l2CameraConfig c, const std::string& field) {
    try {
      V4l2Camera cam(c);
      ADD_FAILURE() << "accepted a bad " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_TRUE(contains(e.what(), field)) << e.what();
    }
  };
  V4l2CameraConfig c = small();
  c.buffer_count = 1;
  expect_bad(c, "buffer_count");
  c = small(hal::PixelFormat::yuyv);
  c.width = 63;
  expect_bad(c, "even");
  c = small();
  c.fps = -1;
  expect_bad(c, "fps");
  c = small();
  c.reopen_backoff_max_ns = 1;
  expect_bad(c, "reopen_backoff");
  c = small();
  c.device = "";
  expect_bad(c, "V4L2 device name");
}

TEST_F(V4l2CameraTest, StartsStreamingWithTheAskedFormat) {
  V4l2Camera cam(small(), *dev);
  ASSERT_EQ(cam.start(), hal::IoStatus::ok) << cam.last_error();
  EXPECT_EQ(cam.device_path(), "/dev/video3");
  EXPECT_EQ(cam.card_name(), "Fake Cam");
  EXPECT_EQ(cam.driver_name(), "fake");
  EXPECT_EQ(cam.device_format().width, 64U);
  EXPECT_EQ(cam.device_format().fourcc, V4L2_PIX_FMT_GREY);
  EXPECT_DOUBLE_EQ(cam.frame_rate_fps(), 30.0);
  EXPECT_EQ(dev->tpf_num, 1U);
  EXPECT_EQ(dev->tpf_den, 30U);
  EXPECT_EQ(cam.buffer_count(), 4U);
  EXPECT_EQ(dev->queued_count(), 4U);
  EXPECT_EQ(dev->live_maps, 4);
  EXPECT_TRUE(dev->streaming);
  EXPECT_EQ(cam.timestamp_source(), TimestampSource::end_of_frame);
  cam.stop();
  EXPECT_FALSE(dev->streaming);
  EXPECT_EQ(dev->live_maps, 0);
  EXPECT_EQ(dev->current_fd, -1) << "closed";
  hal::Frame f;
  EXPECT_EQ(cam.acquire(f, 0), hal::IoStatus::not_started);
}

TEST_F(V4l2CameraTest, StartFailuresSayWhatTheDeviceGave) {
  {
    dev->force_format = true;
    dev->forced = v4l2_pix_format{};
    dev->forced.width = 32;
    dev->forced.height = 24;
    dev->forced.pixelformat = V4L2_PIX_FMT_YUYV;
    dev->forced.bytesperline = 64;
    dev->forced.sizeimage = 64 * 24;
    V4l2Camera cam(small(), *dev);
    EXPECT_EQ(cam.start(), hal::IoStatus::unsupported);
    EXPECT_EQ(cam.last_error(), "/dev/video3 (Fake Cam): device gave YUYV 32x24, asked GREY 64x48");
    EXPECT_EQ(dev->current_fd, -1) << "closed after the failure";
    dev->force_format = false;
  }
  {
    dev->rate_settable = false;
    dev->fixed_num = 1001;
    dev->fixed_den = 60000;
    V4l2Camera cam(small(), *dev);
    EXPECT_EQ(cam.start(), hal::IoStatus::unsupported);
    EXPECT_TRUE(contains(cam.last_error(), "device gave 59.940 fps (1001/60000 s per frame), asked 30.000 fps"))
        << cam.last_error();
    V4l2CameraConfig c = small();
    c.fps = 60.0;  // within the 1 % tolerance
    V4l2Camera cam60(c, *dev);
    EXPECT_EQ(cam60.start(), hal::IoStatus::ok) << cam60.last_error();
    EXPECT_NEAR(cam60.frame_rate_fps(), 59.94, 0.01);
    dev->rate_settable = true;
  }
  {
    dev->timestamp_flags = V4L2_BUF_FLAG_TIMESTAMP_COPY;
    V4l2Camera cam(small(), *dev);
    EXPECT_EQ(cam.start(), hal::IoStatus::unsupported);
    EXPECT_TRUE(contains(cam.last_error(), "not CLOCK_MONOTONIC")) << cam.last_error();
    EXPECT_EQ(dev->live_maps, 0) << "nothing left mapped";
    dev->timestamp_flags = V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC;
  }
  {
    dev->device_caps = V4L2_CAP_VIDEO_CAPTURE_MPLANE | V4L2_CAP_STREAMING;
    V4l2Camera cam(small(), *dev);
    EXPECT_EQ(cam.start(), hal::IoStatus::unsupported);
    EXPECT_TRUE(contains(cam.last_error(), "multi-planar")) << cam.last_error();
    dev->device_caps = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_READWRITE;
    V4l2Camera cam2(small(), *dev);
    EXPECT_EQ(cam2.start(), hal::IoStatus::unsupported);
    EXPECT_TRUE(contains(cam2.last_error(), "V4L2_CAP_STREAMING")) << cam2.last_error();
    dev->device_caps = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING;
  }
  {
    dev->present = false;
    V4l2CameraConfig c = small();
    c.device = "usb-Cam-video-index0";
    V4l2Camera cam(c, *dev);
    EXPECT_EQ(cam.start(), hal::IoStatus::no_device);
    EXPECT_TRUE(contains(cam.last_error(), "/dev/v4l/by-id/usb-Cam-video-index0: no such device")) << cam.last_error();
    dev->present = true;
  }
  {
    dev->reqbufs_error = EBUSY;
    V4l2Camera cam(small(), *dev);
    EXPECT_EQ(cam.start(), hal::IoStatus::io_error);
    EXPECT_TRUE(contains(cam.last_error(), "VIDIOC_REQBUFS")) << cam.last_error();
    EXPECT_TRUE(contains(cam.last_error(), "EBUSY")) << cam.last_error();
  }
}

TEST_F(V4l2CameraTest, HandsOnBuffersInPlaceAndCyclesThem) {
  V4l2CameraConfig c = small();
  c.nominal_exposure_us = 4000;  // the fake has no exposure control
  c.readout_ns = 10 * ms;
  V4l2Camera cam(c, *dev);
  ASSERT_EQ(cam.start(), hal::IoStatus::ok) << cam.last_error();
  free_running();
  std::set<const std::uint8_t*> pointers;
  std::int64_t last_t = 0;
  for (std::uint64_t k = 0; k < 12; ++k) {
    hal::Frame f;
    ASSERT_EQ(cam.acquire(f, 100 * ms), hal::IoStatus::ok) << k;
    EXPECT_EQ(f.buffer_index, k % 4) << "kernel order: the oldest queued buffer fills first";
    EXPECT_EQ(f.data, dev->buffer(f.buffer_index)) << "zero copy: the mmap'ed buffer itself";
    EXPECT_EQ(f.info.seq, k);
    EXPECT_EQ(f.info.width, 64U);
    EXPECT_EQ(f.info.stride_bytes, 64U);
    EXPECT_EQ(f.info.format, hal::PixelFormat::grey8);
    EXPECT_EQ(f.info.exposure_us, 4000);
    EXPECT_EQ(f.size_bytes, 64U * 48U);
    EXPECT_EQ(f.data[5], static_cast<std::uint8_t>(15 + k)) << "the fake's fill pattern of frame k";
    // EOF stamp = capture time (the fake's clock); mid-exposure = EOF - readout - exposure / 2.
    EXPECT_EQ(f.info.t_ns, dev->mono_ns - 10 * ms - 2 * ms);
    EXPECT_GT(f.info.t_ns, last_t);
    last_t = f.info.t_ns;
    pointers.insert(f.data);
    cam.release(f.buffer_index);
  }
  EXPECT_EQ(pointers.size(), 4U);
  const V4l2CameraStats s = cam.detailed_stats();
  EXPECT_EQ(s.hal.frames, 12U);
  EXPECT_EQ(s.hal.dropped, 0U);
  EXPECT_EQ(s.hal.errors, 0U);
  EXPECT_EQ(s.conversions, 0U);
  EXPECT_EQ(dev->wakes, 12) << "each release wakes the capture thread";
}

TEST_F(V4l2CameraTest, StartOfExposureStampsMoveForward) {
  dev->timestamp_flags = V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | V4L2_BUF_FLAG_TSTAMP_SRC_SOE;
  V4l2CameraConfig c = small();
  c.nominal_exposure_us = 4000;
  V4l2Camera cam(c, *dev);
  ASSERT_EQ(cam.start(), hal::IoStatus::ok);
  EXPECT_EQ(cam.timestamp_source(), TimestampSource::start_of_exposure);
  ASSERT_TRUE(dev->capture());
  hal::Frame f;
  ASSERT_EQ(cam.acquire(f, 0), hal::IoStatus::ok);
  EXPECT_EQ(f.info.t_ns, dev->mono_ns + 2 * ms);
}

TEST_F(V4l2CameraTest, CountsFramesDroppedWhileTheConsumerHoldsEveryBuffer) {
  V4l2Camera cam(small(), *dev);
  ASSERT_EQ(cam.start(), hal::IoStatus::ok);
  hal::Frame held[4];
  for (auto& f : held) {
    ASSERT_TRUE(dev->capture());
    ASSERT_EQ(cam.acquire(f, 0), hal::IoStatus::ok);
  }
  EXPECT_FALSE(dev->capture());  // three frames with no buffer queued: numbered, lost
  EXPECT_FALSE(dev->capture());
  EXPECT_FALSE(dev->capture());
  hal::Frame f;
  EXPECT_EQ(cam.acquire(f, 5 * ms), hal::IoStatus::timeout);
  cam.release(held[0].buffer_index);
  EXPECT_FALSE(dev->is_queued(held[0].buffer_index)) << "release() only marks it";
  EXPECT_EQ(cam.acquire(f, 0), hal::IoStatus::timeout);  // the capture thread queues it
  EXPECT_TRUE(dev->is_queued(held[0].buffer_index));
  ASSERT_TRUE(dev->capture());
  ASSERT_EQ(cam.acquire(f, 0), hal::IoStatus::ok);
  EXPECT_EQ(f.info.seq, 7U);
  EXPECT_EQ(f.buffer_index, held[0].buffer_index);
  const V4l2CameraStats s = cam.detailed_stats();
  EXPECT_EQ(s.hal.dropped, 3U);
  EXPECT_EQ(s.timeouts, 2U);
  cam.release(held[0].buffer_index);
  cam.release(held[0].buffer_index);  // twice: not held any more
  EXPECT_EQ(cam.detailed_stats().bad_releases, 1U);
  cam.release(99);
  EXPECT_EQ(cam.stats().errors, 2U);
}

TEST_F(V4l2CameraTest, BadBuffersAreRequeuedAndCounted) {
  V4l2Camera cam(small(), *dev);
  ASSERT_EQ(cam.start(), hal::IoStatus::ok);
  dev->next_frame_flags = V4L2_BUF_FLAG_ERROR;
  ASSERT_TRUE(dev->capture());
  dev->next_bytesused_short = 100;
  ASSERT_TRUE(dev->capture());
  ASSERT_TRUE(dev->capture());
  hal::Frame f;
  ASSERT_EQ(cam.acquire(f, 0), hal::IoStatus::ok);
  EXPECT_EQ(f.info.seq, 2U);
  const V4l2CameraStats s = cam.detailed_stats();
  EXPECT_EQ(s.buffer_error_flags, 1U);
  EXPECT_EQ(s.short_frames, 1U);
  EXPECT_EQ(s.hal.dropped, 2U) << "unusable frames are lost to the consumer";
  EXPECT_EQ(dev->queued_count(), 3U) << "both bad buffers went back to the device";
}

TEST_F(V4l2CameraTest, ConvertsYuyvIntoItsOwnBuffer) {
  dev = std::make_unique<FakeV4l2Device>(64 * 48 * 2);
  V4l2Camera cam(small(hal::PixelFormat::yuyv), *dev);
  ASSERT_EQ(cam.start(), hal::IoStatus::ok) << cam.last_error();
  ASSERT_TRUE(dev->capture());
  hal::Frame f;
  ASSERT_EQ(cam.acquire(f, 0), hal::IoStatus::ok);
  EXPECT_EQ(f.info.format, hal::PixelFormat::grey8);
  EXPECT_EQ(f.info.stride_bytes, 64U);
  EXPECT_EQ(f.size_bytes, 64U * 48U);
  EXPECT_NE(f.data, dev->buffer(f.buffer_index)) << "a copy";
  const std::uint8_t* src = dev->buffer(f.buffer_index);
  for (std::uint32_t y = 0; y < 48; y += 7) {
    for (std::uint32_t x = 0; x < 64; x += 5) {
      ASSERT_EQ(f.data[y * 64 + x], src[y * 128 + 2 * x]) << x << "," << y;
    }
  }
  EXPECT_EQ(cam.detailed_stats().conversions, 1U);
}

TEST_F(V4l2CameraTest, HandsOnY16InPlaceWhenConversionIsOff) {
  V4l2CameraConfig c = small(hal::PixelFormat::y16);
  c.convert_to_grey8 = false;
  dev = std::make_unique<FakeV4l2Device>((64 * 2 + 16) * 48);
  dev->bytesperline_pad = 16;
  V4l2Camera cam(c, *dev);
  ASSERT_EQ(cam.start(), hal::IoStatus::ok) << cam.last_error();
  ASSERT_TRUE(dev->capture());
  hal::Frame f;
  ASSERT_EQ(cam.acquire(f, 0), hal::IoStatus::ok);
  EXPECT_EQ(f.info.format, hal::PixelFormat::y16);
  EXPECT_EQ(f.info.stride_bytes, 64U * 2U + 16U);
  EXPECT_EQ(f.data, dev->buffer(f.buffer_index));
  EXPECT_EQ(cam.detailed_stats().conversions, 0U);
}

TEST_F(V4l2CameraTest, AppliesControlsAndReportsMissingOnes) {
  dev->add_control(V4L2_CID_EXPOSURE_AUTO, 0, 3, V4L2_EXPOSURE_APERTURE_PRIORITY);
  dev->add_control(V4L2_CID_EXPOSURE_ABSOLUTE, 1, 5000, 156);
  V4l2CameraConfig c = small();
  c.exposure_us = 2049;  // 20.49 units of 100 us -> 20
  c.gain = 2.0F;         // the fake has no gain control
  V4l2Camera cam(c, *dev);
  ASSERT_EQ(cam.start(), hal::IoStatus::ok) << cam.last_error();
  EXPECT_EQ(dev->value(V4L2_CID_EXPOSURE_AUTO), V4L2_EXPOSURE_MANUAL);
  EXPECT_EQ(dev->value(V4L2_CID_EXPOSURE_ABSOLUTE), 20);
  EXPECT_EQ(cam.exposure_us(), 2000);
  bool saw_gain = false;
  for (const V4l2ControlReport& r : cam.controls()) {
    if (std::string(r.name) == "gain") {
      saw_gain = true;
      EXPECT_FALSE(r.present);
      EXPECT_TRUE(r.requested);
      EXPECT_EQ(r.note, "absent: skipped");
    }
    if (std::string(r.name) == "exposure_absolute") {
      EXPECT_TRUE(r.applied);
      EXPECT_EQ(r.value, 20);
      EXPECT_EQ(r.maximum, 5000);
    }
  }
  EXPECT_TRUE(saw_gain);
  EXPECT_EQ(cam.set_gain(1.5F), hal::IoStatus::unsupported);
  EXPECT_EQ(cam.set_exposure_us(600'000), hal::IoStatus::bad_data) << "above 5000 * 100 us";
  dev->set_value(V4L2_CID_EXPOSURE_AUTO, V4L2_EXPOSURE_APERTURE_PRIORITY);
  EXPECT_EQ(cam.set_exposure_us(8000), hal::IoStatus::ok);
  EXPECT_EQ(dev->value(V4L2_CID_EXPOSURE_AUTO), V4L2_EXPOSURE_MANUAL) << "manual first";
  EXPECT_EQ(cam.exposure_us(), 8000);
  ASSERT_TRUE(dev->capture());
  hal::Frame f;
  ASSERT_EQ(cam.acquire(f, 0), hal::IoStatus::ok);
  EXPECT_EQ(f.info.exposure_us, 8000);
  EXPECT_EQ(f.info.t_ns, dev->mono_ns - 4 * ms) << "EOF - E/2 with the read-back exposure";
  dev->set_value(V4L2_CID_EXPOSURE_ABSOLUTE, 33);  // the device's auto exposure moved it
  EXPECT_EQ(cam.refresh_exposure(), hal::IoStatus::ok);
  EXPECT_EQ(cam.exposure_us(), 3300);
}

TEST_F(V4l2CameraTest, GainInUnitsOfTheUnityValue) {
  dev->add_control(V4L2_CID_AUTOGAIN, 0, 1, 1);
  dev->add_control(V4L2_CID_GAIN, 16, 255, 16);  // 4.4 fixed point: 16 = 1x
  V4l2CameraConfig c = small();
  c.gain = 2.5F;
  V4l2Camera cam(c, *dev);
  ASSERT_EQ(cam.start(), hal::IoStatus::ok) << cam.last_error();
  EXPECT_EQ(dev->value(V4L2_CID_AUTOGAIN), 0) << "manual gain turns auto gain off";
  EXPECT_EQ(dev->value(V4L2_CID_GAIN), 40);
  EXPECT_EQ(cam.set_gain(4.0F), hal::IoStatus::ok);
  EXPECT_EQ(dev->value(V4L2_CID_GAIN), 64);
  EXPECT_EQ(cam.set_gain(100.0F), hal::IoStatus::bad_data);
  ASSERT_TRUE(dev->capture());
  hal::Frame f;
  ASSERT_EQ(cam.acquire(f, 0), hal::IoStatus::ok);
  EXPECT_FLOAT_EQ(f.info.gain, 4.0F);
}

TEST_F(V4l2CameraTest, ExternalTriggerNeedsItsControl) {
  V4l2CameraConfig c = small();
  c.external_trigger = true;
  c.trigger_control_id = V4L2_CID_USER_BASE + 0x1000;
  V4l2Camera cam(c, *dev);
  EXPECT_EQ(cam.start(), hal::IoStatus::unsupported);
  EXPECT_TRUE(contains(cam.last_error(), "external trigger control")) << cam.last_error();
  dev->add_control(c.trigger_control_id, 0, 1, 0);
  V4l2Camera cam2(c, *dev);
  EXPECT_EQ(cam2.start(), hal::IoStatus::ok) << cam2.last_error();
  EXPECT_EQ(dev->value(c.trigger_control_id), 1);
}

TEST_F(V4l2CameraTest, UnplugThenReplugReopensWithBackoff) {
  V4l2Camera cam(small(), *dev);
  ASSERT_EQ(cam.start(), hal::IoStatus::ok);
  free_running();
  hal::Frame f;
  for (int k = 0; k < 3; ++k) {
    ASSERT_EQ(cam.acquire(f, 100 * ms), hal::IoStatus::ok);
    cam.release(f.buffer_index);
  }
  const std::uint64_t seq_before = f.info.seq;
  dev->unplug();
  const std::int64_t t_lost = dev->mono_ns;
  EXPECT_EQ(cam.acquire(f, 100 * ms), hal::IoStatus::no_device);
  EXPECT_EQ(dev->current_fd, -1) << "closed at once";
  EXPECT_EQ(dev->live_maps, 0);
  // While unplugged: attempts at +10, +30 (10 + 20), +70, +150, +230 ms (wait doubles to the 80 ms bound).
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(cam.acquire(f, 40 * ms), hal::IoStatus::no_device);
  }
  const int opens_before = 1;
  ASSERT_GE(dev->opens, opens_before + 4);
  EXPECT_EQ(dev->open_times[1] - t_lost, 10 * ms);
  EXPECT_EQ(dev->open_times[2] - dev->open_times[1], 20 * ms);
  EXPECT_EQ(dev->open_times[3] - dev->open_times[2], 40 * ms);
  EXPECT_EQ(dev->open_times[4] - dev->open_times[3], 80 * ms);
  if (dev->opens > 5) {
    EXPECT_EQ(dev->open_times[5] - dev->open_times[4], 80 * ms) << "bounded";
  }
  dev->replug();
  ASSERT_EQ(cam.acquire(f, 200 * ms), hal::IoStatus::ok);
  EXPECT_GT(f.info.seq, seq_before) << "the frame counter continues across the reopen";
  cam.release(f.buffer_index);
  const V4l2CameraStats s = cam.detailed_stats();
  EXPECT_EQ(s.hal.reopens, 1U);
  EXPECT_EQ(s.device_lost, 1U);
  EXPECT_EQ(s.reopen_attempts, s.reopen_failures + 1U);
  EXPECT_EQ(s.stream_errors, 1U);
  EXPECT_EQ(dev->streamons, 2);
}

TEST_F(V4l2CameraTest, LossFoundByRequeueingIsReportedToo) {
  V4l2Camera cam(small(), *dev);
  ASSERT_EQ(cam.start(), hal::IoStatus::ok);
  ASSERT_TRUE(dev->capture());
  hal::Frame f;
  ASSERT_EQ(cam.acquire(f, 0), hal::IoStatus::ok);
  cam.release(f.buffer_index);
  dev->unplug();
  dev->replug();  // back before the next acquire: only the QBUF of the released buffer sees ENODEV
  EXPECT_EQ(cam.acquire(f, 100 * ms), hal::IoStatus::no_device) << "not hidden by a quick reopen";
  EXPECT_EQ(cam.detailed_stats().device_lost, 1U);
  EXPECT_EQ(cam.acquire(f, 30 * ms), hal::IoStatus::timeout) << "reopened after 10 ms; no frame";
  EXPECT_EQ(cam.stats().reopens, 1U);
}

TEST_F(V4l2CameraTest, GivesUpAfterMaxAttempts) {
  V4l2CameraConfig c = small();
  c.max_reopen_attempts = 3;
  V4l2Camera cam(c, *dev);
  ASSERT_EQ(cam.start(), hal::IoStatus::ok);
  dev->unplug();
  hal::Frame f;
  for (int i = 0; i < 20; ++i) {
    EXPECT_EQ(cam.acquire(f, 50 * ms), hal::IoStatus::no_device);
  }
  EXPECT_EQ(cam.detailed_stats().reopen_attempts, 3U);
  EXPECT_EQ(dev->opens, 1 + 3);
  dev->replug();
  EXPECT_EQ(cam.acquire(f, 50 * ms), hal::IoStatus::no_device) << "given up until stop/start";
  cam.stop();
  ASSERT_EQ(cam.start(), hal::IoStatus::ok) << cam.last_error();
}

TEST_F(V4l2CameraTest, HeldFrameStaysValidAcrossAnEioReopen) {
  dev->busy_while_mapped = true;  // vb2: the old queue stays owned while its buffers are mapped
  V4l2Camera cam(small(), *dev);
  ASSERT_EQ(cam.start(), hal::IoStatus::ok);
  ASSERT_TRUE(dev->capture());
  hal::Frame held;
  ASSERT_EQ(cam.acquire(held, 0), hal::IoStatus::ok);
  const std::uint8_t first = held.data[0];
  dev->dqbuf_error = EIO;
  hal::Frame f;
  EXPECT_EQ(cam.acquire(f, 0), hal::IoStatus::io_error);
  EXPECT_TRUE(dev->mapped(held.data)) << "the consumer's frame is still mapped";
  EXPECT_EQ(held.data[0], first);
  EXPECT_EQ(dev->live_maps, 1);
  EXPECT_TRUE(contains(cam.last_error(), "streaming failed (EIO)")) << cam.last_error();
  // Reopen attempts fail with EBUSY while the old mapping lives.
  EXPECT_EQ(cam.acquire(f, 15 * ms), hal::IoStatus::io_error);
  EXPECT_GE(cam.detailed_stats().reopen_failures, 1U);
  EXPECT_TRUE(contains(cam.last_error(), "EBUSY")) << cam.last_error();
  cam.release(held.buffer_index);
  free_running();
  ASSERT_EQ(cam.acquire(f, 200 * ms), hal::IoStatus::ok) << cam.last_error();
  EXPECT_FALSE(dev->mapped(held.data) && dev->live_maps > 4);
  EXPECT_EQ(dev->live_maps, 4);
  EXPECT_EQ(cam.stats().reopens, 1U);
}

TEST_F(V4l2CameraTest, HeldIndexIsQueuedOnlyAfterItsRelease) {
  V4l2Camera cam(small(), *dev);  // a replugged USB camera: a new device, no EBUSY
  ASSERT_EQ(cam.start(), hal::IoStatus::ok);
  ASSERT_TRUE(dev->capture());
  hal::Frame held;
  ASSERT_EQ(cam.acquire(held, 0), hal::IoStatus::ok);
  dev->unplug();
  hal::Frame f;
  EXPECT_EQ(cam.acquire(f, 0), hal::IoStatus::no_device);
  dev->replug();
  EXPECT_EQ(cam.acquire(f, 20 * ms), hal::IoStatus::timeout) << "reopened; no frame yet";
  EXPECT_EQ(cam.stats().reopens, 1U);
  EXPECT_EQ(dev->queued_count(), 3U);
  EXPECT_FALSE(dev->is_queued(held.buffer_index)) << "never two holders of one index";
  EXPECT_TRUE(dev->mapped(held.data));
  EXPECT_EQ(dev->live_maps, 5) << "4 of the new stream + the held one";
  cam.release(held.buffer_index);
  EXPECT_EQ(cam.acquire(f, 0), hal::IoStatus::timeout);
  EXPECT_TRUE(dev->is_queued(held.buffer_index));
  EXPECT_EQ(dev->live_maps, 4);
  EXPECT_EQ(cam.detailed_stats().requeued_late, 1U);
}

TEST_F(V4l2CameraTest, TimesOutWithoutFrames) {
  V4l2Camera cam(small(), *dev);
  ASSERT_EQ(cam.start(), hal::IoStatus::ok);
  hal::Frame f;
  const std::int64_t t0 = dev->mono_ns;
  EXPECT_EQ(cam.acquire(f, 25 * ms), hal::IoStatus::timeout);
  EXPECT_EQ(dev->mono_ns - t0, 25 * ms) << "waited the whole timeout in poll";
  EXPECT_EQ(cam.acquire(f, 0), hal::IoStatus::timeout);
  EXPECT_EQ(cam.detailed_stats().timeouts, 2U);
}

}  // namespace
}  // namespace vio::drivers
