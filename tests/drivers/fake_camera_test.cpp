// FakeCamera honours the hal::Camera contract: statuses, waiting through the clock, frames with
// increasing seq, their schedule's t_ns and the data pattern, V4L2-like drops when the consumer
// holds the buffers, bad releases, controls and injected faults.
#include <gtest/gtest.h>

#include <atomic>
#include <limits>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "vio/drivers/fake_camera.hpp"
#include "vio/drivers/fake_clock.hpp"

namespace vio::drivers {
namespace {

constexpr std::int64_t ms = 1'000'000;

FakeCameraConfig small_config(std::uint32_t buffers = 3) {
  FakeCameraConfig c;
  c.width = 20;
  c.height = 6;
  c.buffer_count = buffers;
  c.t0_ns = 0;
  c.period_ns = 50 * ms;
  return c;
}

// Every byte of the frame, padding included, matches the documented pattern.
void expect_pattern(const hal::Frame& f) {
  ASSERT_NE(f.data, nullptr);
  ASSERT_GE(f.size_bytes, static_cast<std::size_t>(f.info.stride_bytes) * f.info.height);
  for (std::uint32_t y = 0; y < f.info.height; ++y) {
    for (std::uint32_t x = 0; x < f.info.stride_bytes; ++x) {
      ASSERT_EQ(f.data[static_cast<std::size_t>(y) * f.info.stride_bytes + x],
                FakeCamera::pattern_pixel(f.info.seq, x, y, f.info.width))
          << "seq " << f.info.seq << " x " << x << " y " << y;
    }
  }
}

TEST(FakeCamera, RejectsBadConfigNamingTheField) {
  FakeClock clock;
  auto expect_bad = [&](FakeCameraConfig c, const std::string& field) {
    try {
      FakeCamera cam(clock, std::move(c));
      ADD_FAILURE() << "accepted a bad " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  auto c = small_config();
  c.width = 0;
  expect_bad(c, "width");
  c = small_config();
  c.stride_bytes = 10;
  expect_bad(c, "stride_bytes");
  c = small_config();
  c.buffer_count = 0;
  expect_bad(c, "buffer_count");
  c = small_config();
  c.period_ns = 0;
  expect_bad(c, "period_ns");
  c = small_config();
  c.schedule_t_ns = {0, 10, 10};
  expect_bad(c, "entry 2");
  c = small_config();
  c.exposure_us = 0;
  expect_bad(c, "exposure");
}

TEST(FakeCamera, AcquireBeforeStartIsNotStarted) {
  FakeClock clock;
  FakeCamera fake(clock, small_config());
  hal::Camera& cam = fake;
  hal::Frame f;
  EXPECT_EQ(cam.acquire(f, 0), hal::IoStatus::not_started);
}

TEST(FakeCamera, FramesCarryIncreasingSeqScheduleTimesAndThePattern) {
  FakeClock clock;
  auto cfg = small_config();
  cfg.stride_bytes = 24;  // 4 bytes of row padding
  cfg.exposure_us = 3000;
  cfg.gain = 2.0F;
  FakeCamera fake(clock, cfg);
  hal::Camera& cam = fake;
  ASSERT_EQ(cam.start(), hal::IoStatus::ok);
  for (std::uint64_t k = 0; k < 10; ++k) {
    hal::Frame f;
    ASSERT_EQ(cam.acquire(f, 100 * ms), hal::IoStatus::ok) << "frame " << k;
    EXPECT_EQ(f.info.seq, k);
    EXPECT_EQ(f.info.t_ns, static_cast<std::int64_t>(k) * 50 * ms);
    EXPECT_EQ(clock.now_ns(), f.info.t_ns) << "acquire woke at the frame's arrival";
    EXPECT_EQ(f.info.width, 20U);
    EXPECT_EQ(f.info.height, 6U);
    EXPECT_EQ(f.info.stride_bytes, 24U);
    EXPECT_EQ(f.info.format, hal::PixelFormat::grey8);
    EXPECT_EQ(f.info.exposure_us, 3000);
    EXPECT_EQ(f.info.gain, 2.0F);
    expect_pattern(f);
    cam.release(f.buffer_index);
  }
  const auto s = cam.stats();
  EXPECT_EQ(s.frames, 10U);
  EXPECT_EQ(s.dropped, 0U);
  EXPECT_EQ(s.errors, 0U);
}

TEST(FakeCamera, PatternEncodesTheFrameCounter) {
  // The 8-byte little-endian stamp at the start of row 0.
  const std::uint64_t seq = 0x0102030405060708ULL;
  for (std::uint32_t x = 0; x < 8; ++x) {
    EXPECT_EQ(FakeCamera::pattern_pixel(seq, x, 0, 20), 8U - x);
  }
  EXPECT_EQ(FakeCamera::pattern_pixel(3, 5, 2, 20), 10U);
  EXPECT_EQ(FakeCamera::pattern_pixel(3, 20, 2, 20), 0U) << "padding";
}

TEST(FakeCamera, TimeoutWhenNoFrameArrivesInTime) {
  FakeClock clock;
  FakeCamera fake(clock, small_config());
  hal::Camera& cam = fake;
  ASSERT_EQ(cam.start(), hal::IoStatus::ok);
  hal::Frame f;
  ASSERT_EQ(cam.acquire(f, 0), hal::IoStatus::ok);  // frame 0 at t = 0
  cam.release(f.buffer_index);
  EXPECT_EQ(cam.acquire(f, 0), hal::IoStatus::timeout);
  EXPECT_EQ(cam.acquire(f, 10 * ms), hal::IoStatus::timeout);
  EXPECT_EQ(clock.now_ns(), 10 * ms);
  ASSERT_EQ(cam.acquire(f, 100 * ms), hal::IoStatus::ok);
  EXPECT_EQ(f.info.seq, 1U);
  EXPECT_EQ(clock.now_ns(), 50 * ms);
}

TEST(FakeCamera, LatencyDelaysAvailabilityNotTheTimestamp) {
  FakeClock clock;
  auto cfg = small_config();
  cfg.latency_ns = 5 * ms;
  FakeCamera fake(clock, cfg);
  ASSERT_EQ(fake.start(), hal::IoStatus::ok);
  hal::Frame f;
  EXPECT_EQ(fake.acquire(f, 0), hal::IoStatus::timeout);
  ASSERT_EQ(fake.acquire(f, 10 * ms), hal::IoStatus::ok);
  EXPECT_EQ(f.info.t_ns, 0);
  EXPECT_EQ(clock.now_ns(), 5 * ms);
}

TEST(FakeCamera, DropsFramesWhileTheConsumerHoldsEveryBuffer) {
  FakeClock clock;
  FakeCamera fake(clock, small_config(3));
  hal::Camera& cam = fake;
  ASSERT_EQ(cam.start(), hal::IoStatus::ok);
  hal::Frame held[3];
  for (auto& f : held) {
    ASSERT_EQ(cam.acquire(f, 100 * ms), hal::IoStatus::ok);  // frames 0, 1, 2; clock 100 ms
  }
  EXPECT_EQ(fake.buffers_held(), 3U);
  hal::Frame f;
  // Frames at 150 and 200 ms find no free buffer.
  EXPECT_EQ(cam.acquire(f, 120 * ms), hal::IoStatus::timeout);
  EXPECT_EQ(clock.now_ns(), 220 * ms);
  EXPECT_EQ(cam.stats().dropped, 2U);
  cam.release(held[1].buffer_index);
  ASSERT_EQ(cam.acquire(f, 100 * ms), hal::IoStatus::ok);
  EXPECT_EQ(f.info.seq, 5U) << "seq gap of 2 = the dropped frames";
  EXPECT_EQ(f.buffer_index, held[1].buffer_index);
  expect_pattern(f);
  // Held frames were not overwritten.
  expect_pattern(held[0]);
  expect_pattern(held[2]);
  EXPECT_EQ(held[0].info.seq, 0U);
  const auto s = cam.stats();
  EXPECT_EQ(s.frames, 4U);
  EXPECT_EQ(s.dropped, 2U);
}

TEST(FakeCamera, AReleaseAfterAFrameArrivedDoesNotSaveThatFrame) {
  FakeClock clock;
  FakeCamera fake(clock, small_config(1));
  ASSERT_EQ(fake.start(), hal::IoStatus::ok);
  hal::Frame f;
  ASSERT_EQ(fake.acquire(f, 0), hal::IoStatus::ok);  // frame 0, buffer held
  clock.set_ns(60 * ms);                             // frame 1 arrived at 50 ms, no buffer
  fake.release(f.buffer_index);                      // too late for frame 1
  ASSERT_EQ(fake.acquire(f, 100 * ms), hal::IoStatus::ok);
  EXPECT_EQ(f.info.seq, 2U);
  EXPECT_EQ(fake.stats().dropped, 1U);
}

TEST(FakeCamera, ASlowConsumerGetsTheOldestFramesAndTheNewestAreDropped) {
  FakeClock clock;
  FakeCamera fake(clock, small_config(4));
  ASSERT_EQ(fake.start(), hal::IoStatus::ok);
  clock.set_ns(1000 * ms);  // frames 0..20 arrived; 4 buffers
  hal::Frame f;
  ASSERT_EQ(fake.acquire(f, 0), hal::IoStatus::ok);
  EXPECT_EQ(f.info.seq, 0U);
  EXPECT_EQ(fake.stats().dropped, 17U);
  fake.release(f.buffer_index);
  for (std::uint64_t k = 1; k < 4; ++k) {
    ASSERT_EQ(fake.acquire(f, 0), hal::IoStatus::ok);
    EXPECT_EQ(f.info.seq, k);
    fake.release(f.buffer_index);
  }
  ASSERT_EQ(fake.acquire(f, 50 * ms), hal::IoStatus::ok);
  EXPECT_EQ(f.info.seq, 21U);
}

TEST(FakeCamera, BadReleasesAreCountedAndIgnored) {
  FakeClock clock;
  FakeCamera fake(clock, small_config(2));
  ASSERT_EQ(fake.start(), hal::IoStatus::ok);
  hal::Frame f;
  ASSERT_EQ(fake.acquire(f, 0), hal::IoStatus::ok);
  fake.release(99);
  fake.release(f.buffer_index);
  fake.release(f.buffer_index);  // double release
  const std::uint32_t other = f.buffer_index == 0 ? 1U : 0U;
  fake.release(other);  // never acquired
  EXPECT_EQ(fake.stats().errors, 3U);
  EXPECT_EQ(fake.buffers_held(), 0U);
  // Both buffers still work.
  clock.set_ns(60 * ms);
  hal::Frame a;
  hal::Frame b;
  ASSERT_EQ(fake.acquire(a, 0), hal::IoStatus::ok);
  clock.set_ns(110 * ms);
  ASSERT_EQ(fake.acquire(b, 0), hal::IoStatus::ok);
  EXPECT_NE(a.buffer_index, b.buffer_index);
}

TEST(FakeCamera, FiniteScheduleEnds) {
  FakeClock clock;
  auto cfg = small_config();
  cfg.schedule_t_ns = {10 * ms, 25 * ms, 70 * ms};
  FakeCamera fake(clock, cfg);
  ASSERT_EQ(fake.start(), hal::IoStatus::ok);
  hal::Frame f;
  for (const std::int64_t t : cfg.schedule_t_ns) {
    ASSERT_EQ(fake.acquire(f, 1000 * ms), hal::IoStatus::ok);
    EXPECT_EQ(f.info.t_ns, t);
    fake.release(f.buffer_index);
  }
  EXPECT_EQ(fake.acquire(f, 1000 * ms), hal::IoStatus::end_of_stream);
}

TEST(FakeCamera, ControlsValidateAndApplyToLaterFrames) {
  FakeClock clock;
  FakeCamera fake(clock, small_config());
  hal::Camera& cam = fake;
  EXPECT_EQ(cam.set_exposure_us(0), hal::IoStatus::bad_data);
  EXPECT_EQ(cam.set_exposure_us(1'000'000), hal::IoStatus::bad_data);
  EXPECT_EQ(cam.set_gain(0.5F), hal::IoStatus::bad_data);
  EXPECT_EQ(cam.set_gain(std::numeric_limits<float>::quiet_NaN()), hal::IoStatus::bad_data);
  ASSERT_EQ(cam.start(), hal::IoStatus::ok);
  hal::Frame f;
  ASSERT_EQ(cam.acquire(f, 0), hal::IoStatus::ok);
  EXPECT_EQ(f.info.exposure_us, 5000);
  cam.release(f.buffer_index);
  ASSERT_EQ(cam.set_exposure_us(1234), hal::IoStatus::ok);
  ASSERT_EQ(cam.set_gain(4.0F), hal::IoStatus::ok);
  ASSERT_EQ(cam.acquire(f, 100 * ms), hal::IoStatus::ok);
  EXPECT_EQ(f.info.exposure_us, 1234);
  EXPECT_EQ(f.info.gain, 4.0F);
}

TEST(FakeCamera, InjectedErrorsAndReopen) {
  FakeClock clock;
  FakeCamera fake(clock, small_config());
  ASSERT_EQ(fake.start(), hal::IoStatus::ok);
  hal::Frame f;
  fake.fail_next_acquires(1);
  EXPECT_EQ(fake.acquire(f, 0), hal::IoStatus::io_error);
  fake.set_connected(false);
  EXPECT_EQ(fake.acquire(f, 0), hal::IoStatus::no_device);
  fake.set_connected(true);
  EXPECT_EQ(fake.acquire(f, 0), hal::IoStatus::ok);
  const auto s = fake.stats();
  EXPECT_EQ(s.errors, 2U);
  EXPECT_EQ(s.reopens, 1U);
}

TEST(FakeCamera, StopKeepsHeldFramesAndRestartSkipsTheGap) {
  FakeClock clock;
  FakeCamera fake(clock, small_config(3));
  ASSERT_EQ(fake.start(), hal::IoStatus::ok);
  hal::Frame held0;
  hal::Frame held1;
  ASSERT_EQ(fake.acquire(held0, 0), hal::IoStatus::ok);  // frame 0
  clock.set_ns(110 * ms);
  ASSERT_EQ(fake.acquire(held1, 0), hal::IoStatus::ok);  // frame 1; frame 2 captured, queued
  EXPECT_EQ(held1.info.seq, 1U);
  fake.stop();
  hal::Frame f;
  EXPECT_EQ(fake.acquire(f, 0), hal::IoStatus::not_started);
  expect_pattern(held0);
  expect_pattern(held1);
  fake.release(held0.buffer_index);
  fake.release(held1.buffer_index);
  EXPECT_EQ(fake.stats().errors, 0U) << "release after stop is allowed";
  clock.set_ns(500 * ms);
  ASSERT_EQ(fake.start(), hal::IoStatus::ok);
  clock.set_ns(600 * ms);
  // All three buffers are free again (the queued frame 2 went back at stop): frames 10, 11, 12.
  hal::Frame g[3];
  for (std::uint64_t k = 0; k < 3; ++k) {
    ASSERT_EQ(fake.acquire(g[k], 0), hal::IoStatus::ok);
    EXPECT_EQ(g[k].info.seq, 10U + k) << "streaming resumes with the frame due at start";
  }
  EXPECT_EQ(fake.stats().dropped, 0U);
  EXPECT_EQ(fake.buffers_held(), 3U);
}

// The pipeline shape the interface is for: a capture thread acquires and hands buffer indices
// to a consumer thread that checks and releases them.
TEST(FakeCamera, CaptureAndReleaseOnDifferentThreads) {
  FakeClock clock;
  auto cfg = small_config(4);
  cfg.period_ns = 1 * ms;
  std::vector<std::int64_t> schedule;
  for (int k = 0; k < 2000; ++k) {
    schedule.push_back(static_cast<std::int64_t>(k) * ms);
  }
  cfg.schedule_t_ns = schedule;
  FakeCamera fake(clock, cfg);
  ASSERT_EQ(fake.start(), hal::IoStatus::ok);

  constexpr std::size_t q = 8;
  std::vector<hal::Frame> slots(q);
  std::atomic<std::uint64_t> head{0};
  std::atomic<std::uint64_t> tail{0};
  std::atomic<bool> done{false};
  std::atomic<std::uint64_t> bad{0};
  std::atomic<std::uint64_t> consumed{0};

  std::thread consumer([&] {
    std::uint64_t last_seq = 0;
    bool first = true;
    for (;;) {
      const std::uint64_t h = head.load(std::memory_order_relaxed);
      if (h == tail.load(std::memory_order_acquire)) {
        if (done.load(std::memory_order_acquire) && h == tail.load(std::memory_order_acquire)) {
          return;
        }
        std::this_thread::yield();
        continue;
      }
      const hal::Frame f = slots[h % q];
      head.store(h + 1U, std::memory_order_release);
      if (!first && f.info.seq <= last_seq) {
        bad.fetch_add(1U);
      }
      first = false;
      last_seq = f.info.seq;
      for (std::uint32_t x = 8; x < f.info.width; ++x) {
        if (f.data[x] != FakeCamera::pattern_pixel(f.info.seq, x, 0, f.info.width)) {
          bad.fetch_add(1U);
        }
      }
      fake.release(f.buffer_index);
      consumed.fetch_add(1U);
    }
  });

  hal::Frame f;
  hal::IoStatus st = hal::IoStatus::ok;
  while ((st = fake.acquire(f, 10 * ms)) != hal::IoStatus::end_of_stream) {
    if (st != hal::IoStatus::ok) {
      continue;
    }
    const std::uint64_t t = tail.load(std::memory_order_relaxed);
    while (t - head.load(std::memory_order_acquire) == q) {
      std::this_thread::yield();
    }
    slots[t % q] = f;
    tail.store(t + 1U, std::memory_order_release);
  }
  done.store(true, std::memory_order_release);
  consumer.join();

  const auto s = fake.stats();
  EXPECT_EQ(bad.load(), 0U);
  EXPECT_EQ(consumed.load(), s.frames);
  EXPECT_EQ(s.frames + s.dropped, 2000U) << "every scheduled frame delivered or counted dropped";
  EXPECT_EQ(s.errors, 0U);
  EXPECT_EQ(fake.buffers_held(), 0U);
}

}  // namespace
}  // namespace vio::drivers
