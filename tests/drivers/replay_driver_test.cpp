// ReplayImu / ReplayCamera / ReplayClock: lossless in-order max-speed replay with the IMU/camera
// watermark, pacing at N x real time, drops when the consumer holds every buffer, end_of_stream,
// and allocation-free acquire()/release()/read().
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cstdio>
#include <cstring>
#include <memory>
#include <thread>
#include <vector>

#include "replay_test_support.hpp"
#include "vio/drivers/replay/euroc_dataset.hpp"
#include "vio/drivers/replay/replay_camera.hpp"
#include "vio/drivers/replay/replay_clock.hpp"
#include "vio/drivers/replay/replay_imu.hpp"
#include "vio/rt/alloc_guard.hpp"
#include "vio/rt/clock.hpp"

namespace vio::drivers {
namespace {
namespace fs = std::filesystem;
using hal::IoStatus;
using test::TempDir;

constexpr int64_t kSecond = 1'000'000'000;

std::shared_ptr<const EurocDataset> open_shared(const fs::path& p) {
  return std::make_shared<const EurocDataset>(EurocDataset::open(p));
}

ReplayClockOptions max_speed(int64_t lead_ns = 0) {
  ReplayClockOptions o;
  o.speed = ReplayClockOptions::kMaxSpeed;
  o.max_imu_lead_ns = lead_ns;
  return o;
}

// Two consumer threads (as in the firmware) read everything at max speed.
TEST(ReplayDriver, MaxSpeedRealDataIsCompleteInOrderWithoutDrops) {
  VIO_REQUIRE_EUROC_MICRO();
  const auto ds = open_shared(test::euroc_micro());
  ReplayClock clock(max_speed());
  ReplayImu imu(ds, clock);
  ReplayCamera cam(ds, clock, ReplayCameraOptions{0, 4});
  ASSERT_EQ(imu.start(), IoStatus::ok);
  ASSERT_EQ(cam.start(), IoStatus::ok);

  std::vector<int64_t> imu_t;
  bool imu_values_match = true;
  std::thread imu_thread([&] {
    std::array<hal::ImuSample, 16> buf{};
    for (;;) {
      std::size_t n = 0;
      const IoStatus s = imu.read(buf, n, kSecond);
      if (s == IoStatus::end_of_stream) break;
      if (s != IoStatus::ok) continue;
      for (std::size_t i = 0; i < n; ++i) {
        const EurocImuRow& row = ds->imu()[imu_t.size()];
        imu_values_match = imu_values_match && buf[i].gyro_rps == row.gyro_rps && buf[i].accel_mps2 == row.accel_mps2 &&
                           buf[i].seq == imu_t.size();
        imu_t.push_back(buf[i].t_ns);
      }
    }
  });
  std::vector<hal::FrameInfo> frames;
  bool pixels_match = true;
  for (;;) {
    hal::Frame f;
    const IoStatus s = cam.acquire(f, 2 * kSecond);
    if (s == IoStatus::end_of_stream) break;
    ASSERT_EQ(s, IoStatus::ok) << hal::to_string(s);
    if (f.info.seq % 30 == 0) {
      const cv::Mat ref = ds->cam0().load_image(f.info.seq);
      pixels_match = pixels_match && f.size_bytes == 752U * 480U && std::memcmp(ref.data, f.data, f.size_bytes) == 0;
    }
    frames.push_back(f.info);
    cam.release(f.buffer_index);
  }
  imu_thread.join();

  ASSERT_EQ(frames.size(), 95U);
  for (std::size_t k = 0; k < frames.size(); ++k) {
    EXPECT_EQ(frames[k].seq, k);
    EXPECT_EQ(frames[k].t_ns, ds->cam0().frames()[k].t_ns);  // the dataset's own stamps
    EXPECT_EQ(frames[k].width, 752U);
    EXPECT_EQ(frames[k].height, 480U);
  }
  EXPECT_TRUE(pixels_match);
  ASSERT_EQ(imu_t.size(), 29120U);
  EXPECT_TRUE(std::is_sorted(imu_t.begin(), imu_t.end()));
  EXPECT_TRUE(std::adjacent_find(imu_t.begin(), imu_t.end()) == imu_t.end());
  EXPECT_TRUE(imu_values_match);
  EXPECT_EQ(cam.stats().frames, 95U);
  EXPECT_EQ(cam.stats().dropped, 0U);
  EXPECT_EQ(cam.stats().errors, 0U);
  EXPECT_EQ(imu.stats().samples, 29120U);
  // At the end both report end_of_stream again and again.
  std::array<hal::ImuSample, 4> buf{};
  std::size_t n = 99;
  EXPECT_EQ(imu.read(buf, n, 0), IoStatus::end_of_stream);
  EXPECT_EQ(n, 0U);
  hal::Frame f;
  EXPECT_EQ(cam.acquire(f, 0), IoStatus::end_of_stream);
}

// One consumer thread polling both readers in any order sees a consistent stream: when frame k
// arrives every IMU sample up to t_k has arrived, and none later than t_k + lead.
void check_watermark(const std::shared_ptr<const EurocDataset>& ds, int64_t lead_ns, bool prefer_camera) {
  ReplayClock clock(max_speed(lead_ns));
  ReplayImu imu(ds, clock);
  ReplayCamera cam(ds, clock, ReplayCameraOptions{0, 3});
  ASSERT_EQ(imu.start(), IoStatus::ok);
  ASSERT_EQ(cam.start(), IoStatus::ok);
  const auto& rows = ds->imu();
  std::size_t imu_got = 0;
  int64_t imu_last_t = INT64_MIN;
  std::size_t frames_got = 0;
  bool imu_done = false;
  bool cam_done = false;
  std::array<hal::ImuSample, 3> buf{};
  for (long iter = 0; !(imu_done && cam_done); ++iter) {
    ASSERT_LT(iter, 50'000'000L) << "replay stalled: imu " << imu_got << " frames " << frames_got;
    if (!cam_done && (prefer_camera || iter % 7 == 0)) {
      hal::Frame f;
      const IoStatus s = cam.acquire(f, 0);
      if (s == IoStatus::end_of_stream) cam_done = true;
      if (s == IoStatus::ok) {
        const int64_t t_k = f.info.t_ns;
        const auto upto = static_cast<std::size_t>(
            std::upper_bound(rows.begin(), rows.end(), t_k, [](int64_t t, const EurocImuRow& r) { return t < r.t_ns; }) -
            rows.begin());
        // Everything up to t_k is out (exactly that much when the IMU may not lead the camera).
        ASSERT_GE(imu_got, upto) << "frame " << f.info.seq << " came before the IMU up to its time";
        if (lead_ns == 0) {
          ASSERT_EQ(imu_got, upto) << "frame " << f.info.seq;
        }
        ASSERT_LE(imu_last_t, t_k + lead_ns) << "IMU ran ahead of frame " << f.info.seq;
        ASSERT_EQ(f.info.seq, frames_got);
        ++frames_got;
        cam.release(f.buffer_index);
      }
    }
    if (!imu_done) {
      std::size_t n = 0;
      const IoStatus s = imu.read(buf, n, 0);
      if (s == IoStatus::end_of_stream) imu_done = true;
      for (std::size_t i = 0; i < n; ++i) {
        ASSERT_EQ(buf[i].t_ns, rows[imu_got].t_ns);
        imu_last_t = buf[i].t_ns;
        ++imu_got;
      }
    }
  }
  EXPECT_EQ(imu_got, rows.size());
  EXPECT_EQ(frames_got, ds->cam0().frames().size());
  EXPECT_EQ(cam.stats().dropped, 0U);
}

TEST(ReplayDriver, WatermarkHoldsOnSyntheticData) {
  TempDir dir;
  // Camera stamps coincide with IMU stamps here; the next test puts them between IMU samples.
  test::SyntheticSpec spec;
  spec.duration_s = 1.0;
  const auto folder = test::write_synthetic(dir.path() / "a", spec);
  const auto ds = open_shared(folder);
  for (const int64_t lead : {int64_t{0}, int64_t{12'000'000}}) {
    check_watermark(ds, lead, true);
    check_watermark(ds, lead, false);
  }
}

TEST(ReplayDriver, WatermarkHoldsWhenFramesFallBetweenImuSamples) {
  TempDir dir;
  EurocWriterLayout layout;
  EurocCameraYaml cam;
  cam.info = {16, 16, 20.0};
  layout.cameras.push_back(cam);
  layout.imu.info.rate_hz = 200.0;
  {
    auto w = EurocWriter::create(dir.path(), layout);
    for (int k = 0; k < 100; ++k) w->write_imu(EurocImuRow{1'000'000'000 + k * 5'000'000LL, {}, {}});
    for (int k = 0; k < 10; ++k) {
      const int64_t t = 1'001'300'000 + k * 50'000'000LL;
      w->write_image(0, t, test::synthetic_image(16, 16, t));
    }
  }
  const auto ds = open_shared(dir.path());
  check_watermark(ds, 0, true);
  check_watermark(ds, 0, false);
}

TEST(ReplayDriver, WatermarkHoldsOnRealData) {
  VIO_REQUIRE_EUROC_MICRO();
  const auto ds = open_shared(test::euroc_micro());
  check_watermark(ds, 0, false);
}

TEST(ReplayDriver, TenTimesRealTime) {
  TempDir dir;
  test::SyntheticSpec spec;
  spec.duration_s = 1.2;
  const auto ds = open_shared(test::write_synthetic(dir.path() / "a", spec));
  ReplayClockOptions opt;
  opt.speed = 10.0;
  ReplayClock clock(opt);
  ReplayImu imu(ds, clock);
  ReplayCamera cam(ds, clock);
  const int64_t wall0 = rt::monotonic_now_ns();
  ASSERT_EQ(imu.start(), IoStatus::ok);
  ASSERT_EQ(cam.start(), IoStatus::ok);
  const int64_t t_end = spec.t0_ns + kSecond;  // one second of data
  std::uint64_t frames_seen = 0;
  std::uint64_t last_seq = 0;
  std::thread cam_thread([&] {
    hal::Frame f;
    while (cam.acquire(f, kSecond) == IoStatus::ok) {
      const int64_t t = f.info.t_ns;
      ++frames_seen;
      last_seq = f.info.seq;
      cam.release(f.buffer_index);
      if (t >= t_end) break;
    }
  });
  std::array<hal::ImuSample, 8> buf{};
  int64_t last_t = 0;
  while (last_t < t_end) {
    std::size_t n = 0;
    const IoStatus s = imu.read(buf, n, kSecond);
    ASSERT_EQ(s, IoStatus::ok) << hal::to_string(s);
    last_t = buf[n - 1].t_ns;
    // Never early: a sample is handed out only once its dataset time is due.
    ASSERT_GE(clock.now_ns(), last_t);
  }
  cam_thread.join();
  const double elapsed_s = static_cast<double>(rt::monotonic_now_ns() - wall0) * 1e-9;
  std::printf("1 s of data at 10x real time took %.3f s\n", elapsed_s);
  // Pacing can only be late, never early, so the lower bound is exact; how late depends on the load
  // of the machine, so the 10x itself is checked on the clock's mapping, not on the wall time.
  EXPECT_GE(elapsed_s, 0.099);
  EXPECT_EQ(clock.monotonic_due_ns(t_end) - clock.monotonic_due_ns(spec.t0_ns), kSecond / 10);
  // A loaded machine may make the consumer miss frames; each one is then counted, never lost silently.
  const auto cs = cam.stats();
  EXPECT_EQ(cs.frames, frames_seen);
  EXPECT_EQ(last_seq + 1, cs.frames + cs.dropped) << "every frame up to the last is delivered or counted";
}

TEST(ReplayDriver, PacedDropsFramesWhileConsumerHoldsEveryBuffer) {
  TempDir dir;
  test::SyntheticSpec spec;
  spec.duration_s = 1.0;  // 20 frames
  const auto ds = open_shared(test::write_synthetic(dir.path() / "a", spec));
  ReplayClockOptions opt;
  opt.speed = 20.0;  // 50 ms of wall time for the sequence
  ReplayClock clock(opt);
  ReplayCamera cam(ds, clock, ReplayCameraOptions{0, 2});
  ASSERT_EQ(cam.start(), IoStatus::ok);
  hal::Frame a;
  hal::Frame b;
  ASSERT_EQ(cam.acquire(a, kSecond), IoStatus::ok);
  ASSERT_EQ(cam.acquire(b, kSecond), IoStatus::ok);
  EXPECT_EQ(a.info.seq, 0U);
  EXPECT_EQ(b.info.seq, 1U);
  // Holding both buffers: every later frame finds no buffer when due and is lost.
  hal::Frame c;
  IoStatus s = IoStatus::timeout;
  for (int i = 0; i < 100 && s == IoStatus::timeout; ++i) s = cam.acquire(c, 100'000'000);
  EXPECT_EQ(s, IoStatus::end_of_stream);
  EXPECT_EQ(cam.stats().dropped, 18U);
  EXPECT_EQ(cam.stats().frames, 2U);
  cam.release(a.buffer_index);
  cam.release(b.buffer_index);
  EXPECT_EQ(cam.stats().errors, 0U);
  cam.release(b.buffer_index);  // double release: ignored and counted
  cam.release(77);              // bogus index
  EXPECT_EQ(cam.stats().errors, 2U);
}

TEST(ReplayDriver, BadFrameIsSkippedCountedAndNamed) {
  TempDir dir;
  test::SyntheticSpec spec;
  spec.duration_s = 0.5;  // 10 frames
  const auto folder = test::write_synthetic(dir.path() / "a", spec);
  const auto ds = open_shared(folder);
  test::write_file(ds->cam0().image_path(4), "garbage, not a png");
  ReplayClock clock(max_speed());
  ReplayImu imu(ds, clock);
  ReplayCamera cam(ds, clock);
  ASSERT_EQ(imu.start(), IoStatus::ok);
  ASSERT_EQ(cam.start(), IoStatus::ok);
  std::thread imu_thread([&] {
    std::array<hal::ImuSample, 4> buf{};
    std::size_t n = 0;
    while (imu.read(buf, n, kSecond) != IoStatus::end_of_stream) {
    }
  });
  std::vector<uint64_t> seqs;
  hal::Frame f;
  IoStatus s;
  while ((s = cam.acquire(f, 2 * kSecond)) == IoStatus::ok) {
    seqs.push_back(f.info.seq);
    cam.release(f.buffer_index);
  }
  imu_thread.join();
  EXPECT_EQ(s, IoStatus::end_of_stream);
  EXPECT_EQ(seqs, (std::vector<uint64_t>{0, 1, 2, 3, 5, 6, 7, 8, 9}));
  EXPECT_EQ(cam.stats().errors, 1U);
  EXPECT_NE(cam.last_error().find(ds->cam0().image_path(4).string()), std::string::npos) << cam.last_error();
}

TEST(ReplayDriver, StatusBeforeStartAndBadArguments) {
  TempDir dir;
  test::SyntheticSpec spec;
  spec.duration_s = 0.2;
  const auto ds = open_shared(test::write_synthetic(dir.path() / "a", spec));
  ReplayClock clock(max_speed());
  ReplayImu imu(ds, clock);
  ReplayCamera cam(ds, clock);
  std::array<hal::ImuSample, 4> buf{};
  std::size_t n = 5;
  EXPECT_EQ(imu.read(buf, n, 0), IoStatus::not_started);
  EXPECT_EQ(n, 0U);
  hal::Frame f;
  EXPECT_EQ(cam.acquire(f, 0), IoStatus::not_started);
  ASSERT_EQ(imu.start(), IoStatus::ok);
  EXPECT_EQ(imu.read(std::span<hal::ImuSample>(), n, 0), IoStatus::bad_data);
  EXPECT_THROW(ReplayCamera(ds, clock, ReplayCameraOptions{1, 4}), std::invalid_argument);
  EXPECT_THROW(ReplayCamera(ds, clock, ReplayCameraOptions{0, 1}), std::invalid_argument);
  EXPECT_THROW(ReplayClock(ReplayClockOptions{-1.0, 0}), std::invalid_argument);
  imu.stop();
  EXPECT_EQ(imu.read(buf, n, 0), IoStatus::not_started);
}

// Stopping the IMU releases the watermark, so a camera-only consumer is not stuck.
TEST(ReplayDriver, StoppedImuNoLongerHoldsTheCamera) {
  TempDir dir;
  test::SyntheticSpec spec;
  spec.duration_s = 0.5;
  const auto ds = open_shared(test::write_synthetic(dir.path() / "a", spec));
  ReplayClock clock(max_speed());
  ReplayImu imu(ds, clock);
  ReplayCamera cam(ds, clock);
  ASSERT_EQ(cam.start(), IoStatus::ok);
  hal::Frame f;
  EXPECT_EQ(cam.acquire(f, 50'000'000), IoStatus::timeout);  // waits for IMU up to frame 0
  imu.stop();
  std::size_t got = 0;
  while (cam.acquire(f, kSecond) == IoStatus::ok) {
    ++got;
    cam.release(f.buffer_index);
  }
  EXPECT_EQ(got, 10U);
}

// A recording with bad stamps, opened with EurocBadTimestamp::skip: the IMU replays strictly
// increasing stamps with contiguous seq, and stats().rejected counts each skipped row once the
// replay has passed its place in the file.
TEST(ReplayDriver, SkippedImuRowsAreCountedAsRejectedWhenPassed) {
  TempDir dir;
  EurocWriterLayout layout;
  EurocCameraYaml cam;
  cam.info = {8, 8, 20.0};
  layout.cameras.push_back(cam);
  layout.imu.info.rate_hz = 200.0;
  EurocWriterOptions faulty;
  faulty.allow_unordered_timestamps = true;
  constexpr int64_t P = 5'000'000;
  {
    auto w = EurocWriter::create(dir.path(), layout, faulty);
    // rows: 1P 2P 2P(dup) 4P 3P(swap) 5P 6P 900P(outlier) 7P 8P, then a last row out of order.
    for (const int64_t k : {1, 2, 2, 4, 3, 5, 6, 900, 7, 8, 1}) w->write_imu(EurocImuRow{k * P, {}, {0.0, 0.0, 9.81}});
    w->write_image(0, P, cv::Mat(8, 8, CV_8UC1, cv::Scalar(0)));
  }
  EurocDatasetOptions skip;
  skip.csv.on_bad_timestamp = EurocBadTimestamp::skip;
  const auto ds = std::make_shared<const EurocDataset>(EurocDataset::open(dir.path(), skip));
  ASSERT_EQ(ds->imu().size(), 7U);
  ReplayClock clock(max_speed(kSecond));
  ReplayImu imu(ds, clock);
  ASSERT_EQ(imu.start(), IoStatus::ok);
  std::array<hal::ImuSample, 1> one{};
  std::vector<uint64_t> rejected_after;  // stats().rejected after each delivered sample
  std::vector<int64_t> t;
  for (;;) {
    std::size_t n = 0;
    const IoStatus st = imu.read(one, n, kSecond);
    if (st == IoStatus::end_of_stream) break;
    ASSERT_EQ(st, IoStatus::ok);
    ASSERT_EQ(one[0].seq, t.size()) << "seq counts accepted rows: a skipped row is no loss";
    t.push_back(one[0].t_ns);
    rejected_after.push_back(imu.stats().rejected);
  }
  EXPECT_EQ(t, (std::vector<int64_t>{1 * P, 2 * P, 4 * P, 5 * P, 6 * P, 7 * P, 8 * P}));
  // The dup sits before 4P, the swapped 3P before 5P, the outlier before 7P, the last row after 8P
  // (passed once 8P, the last sample, is out).
  EXPECT_EQ(rejected_after, (std::vector<uint64_t>{0, 0, 1, 2, 2, 3, 4}));
  EXPECT_EQ(imu.stats().rejected, 4U);
  EXPECT_EQ(imu.stats().samples, 7U);
}

TEST(ReplayDriver, AcquireReleaseAndReadAllocateNothing) {
  TempDir dir;
  test::SyntheticSpec spec;
  spec.duration_s = 1.0;
  const auto ds = open_shared(test::write_synthetic(dir.path() / "a", spec));
  ReplayClock clock(max_speed());
  ReplayImu imu(ds, clock);
  ReplayCamera cam(ds, clock);
  ASSERT_EQ(imu.start(), IoStatus::ok);
  ASSERT_EQ(cam.start(), IoStatus::ok);
  std::array<hal::ImuSample, 5> buf{};
  std::size_t frames = 0;
  std::size_t samples = 0;
  std::size_t allocations = 0;
  bool imu_done = false;
  bool cam_done = false;
  for (long iter = 0; !(imu_done && cam_done) && iter < 10'000'000L; ++iter) {
    const rt::AllocGuard guard;
    if (!cam_done) {
      hal::Frame f;
      const IoStatus s = cam.acquire(f, 1'000'000);
      if (s == IoStatus::ok) {
        ++frames;
        cam.release(f.buffer_index);
      }
      cam_done = s == IoStatus::end_of_stream;
    }
    if (!imu_done) {
      std::size_t n = 0;
      const IoStatus s = imu.read(buf, n, 1'000'000);
      samples += n;
      imu_done = s == IoStatus::end_of_stream;
    }
    (void)cam.stats();
    (void)imu.stats();
    allocations += guard.allocations();
  }
  EXPECT_EQ(frames, 20U);
  EXPECT_EQ(samples, 200U);
  EXPECT_EQ(allocations, 0U);
  // The guard really counts on this thread (so the zero above means something).
  const rt::AllocGuard guard;
  void* volatile p = ::operator new(64);  // a direct call: compilers may not elide it
  ::operator delete(p);
  EXPECT_GE(guard.allocations(), 1U);
}

}  // namespace
}  // namespace vio::drivers
