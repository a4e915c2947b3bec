// The recorder of `vio-firmware --record` (firmware/app/sensor_recorder.hpp) end to end on the fake
// drivers: the SensorPipeline runs FakeImu + FakeCamera (row padding in the frames) with the
// recorder on its sensor tap; the recording is read back with EurocDataset and compared exactly
// (every IMU sample bit for bit, every frame pixel for pixel against the fake's pattern), the
// reader threads allocate nothing with the tap on, the sensor.yaml files give back the calibration,
// and vio-firmware replays the recording. What could not be recorded is counted, never waited for.
#include "sensor_recorder.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "child_process.hpp"
#include "euroc_imu_noise.hpp"
#include "recording_layout.hpp"
#include "replay_calibration.hpp"
#include "vio/drivers/fake_camera.hpp"
#include "vio/drivers/fake_imu.hpp"
#include "vio/drivers/replay/euroc_dataset.hpp"
#include "vio/drivers/replay/euroc_format_error.hpp"
#include "vio/firmware/sensor_pipeline.hpp"
#include "vio/hal/clock.hpp"
#include "vio/rt/alloc_guard.hpp"
#include "vio/rt/clock.hpp"

namespace {

namespace fs = std::filesystem;
using vio::firmware::SensorRecorder;
using vio::firmware::SensorRecorderConfig;

class MonotonicTestClock final : public vio::hal::Clock {
 public:
  std::int64_t now_ns() const override { return vio::rt::monotonic_now_ns(); }
  void sleep_until_ns(std::int64_t t_ns) override { vio::rt::sleep_until_ns(t_ns); }
};

class NullSink final : public vio::firmware::SampleSink {
 public:
  void on_imu(const vio::hal::ImuSample&) noexcept override {}
  void on_frame(const vio::hal::Frame&) noexcept override {}
};

using vio::test::json_number;
using vio::test::read_file;
using vio::test::ScratchDir;

thread_local std::optional<vio::rt::alloc_guard::ScopedRtSection> t_section;
void mark_rt_section(bool entering) {
  if (entering) t_section.emplace();
  else t_section.reset();
}

constexpr std::uint32_t kWidth = 64;
constexpr std::uint32_t kHeight = 48;

// Sample k: values with full double mantissas, so a lossy CSV round trip would show.
vio::hal::ImuSample imu_sample(std::int64_t t0, std::uint64_t k) {
  vio::hal::ImuSample s;
  s.t_ns = t0 + static_cast<std::int64_t>(k) * 5'000'000 + static_cast<std::int64_t>(k % 7);
  const double x = static_cast<double>(k);
  s.gyro_rps = {0.1 * std::sin(x / 3.0), -0.2 * std::cos(x / 7.0), 1.0 / (3.0 + x)};
  s.accel_mps2 = {0.3 * std::sin(x / 11.0), std::sqrt(2.0) * 1e-3 * x, 9.80665 + 1e-9 * x};
  s.temperature_c = 25.0F;
  return s;
}

// The calibration a live run would have: a rotated, offset camera, radtan, noise densities.
vio::firmware::ReplayCalibration test_calibration() {
  vio::firmware::ReplayCalibration c;
  c.cam0.name = "cam0";
  c.cam0.model = vio::core::CameraModelType::kPinholeRadtan;
  c.cam0.width_px = static_cast<int>(kWidth);
  c.cam0.height_px = static_cast<int>(kHeight);
  c.cam0.fx_px = 45.123456789;
  c.cam0.fy_px = 44.987654321;
  c.cam0.cx_px = 31.7;
  c.cam0.cy_px = 24.2;
  c.cam0.distortion = {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05};
  c.cam0.T_i_c = Eigen::Translation3d(0.05, -0.02, 0.01) *
                 Eigen::AngleAxisd(0.3, Eigen::Vector3d(1.0, 2.0, 3.0).normalized());
  c.cam0.rate_hz = 20.0;
  c.imu = vio::test::euroc_imu_noise();
  return c;
}

vio::firmware::FirmwareConfig test_config() {
  vio::firmware::FirmwareConfig cfg;
  cfg.sensors.camera.width_px = static_cast<int>(kWidth);
  cfg.sensors.camera.height_px = static_cast<int>(kHeight);
  cfg.sensors.camera.rate_hz = 20.0;
  cfg.sensors.imu.rate_hz = 200.0;
  cfg.sensors.imu.driver = vio::firmware::ImuDriver::hid;
  return cfg;
}

SensorRecorderConfig recorder_config(std::size_t slots = 16) {
  SensorRecorderConfig rc;
  rc.width = kWidth;
  rc.height = kHeight;
  rc.frame_slots = slots;
  return rc;
}

// The fake camera's frame seq whose t_ns is `t` (schedule t0 + 2.5 ms + k * 50 ms).
std::uint64_t seq_of(std::int64_t t, std::int64_t t0) { return static_cast<std::uint64_t>((t - t0 - 2'500'000) / 50'000'000); }

struct Recorded {
  vio::firmware::SensorPipelineStats pipeline;
  vio::firmware::SensorRecorderStats recorder;
  std::uint64_t rt_allocations = 0;
  std::int64_t t0 = 0;
};

// 2 s of 200 Hz IMU and 20 Hz frames (stride 80 > width 64) through the pipeline with the recorder.
Recorded record(const fs::path& dir) {
  MonotonicTestClock clock;
  Recorded r;
  r.t0 = clock.now_ns() + 300'000'000;
  const std::int64_t t0 = r.t0;
  vio::drivers::FakeImu imu(clock, [t0](std::uint64_t k, vio::hal::ImuSample& out) {
    if (k >= 400) return false;
    out = imu_sample(t0, k);
    return true;
  });
  vio::drivers::FakeCameraConfig cc;
  cc.width = kWidth;
  cc.height = kHeight;
  cc.stride_bytes = 80;
  cc.buffer_count = 4;
  for (int k = 0; k < 40; ++k) cc.schedule_t_ns.push_back(t0 + 2'500'000 + k * 50'000'000LL);
  cc.latency_ns = 3'000'000;
  vio::drivers::FakeCamera camera(clock, cc);
  // A slot for each of the 40 frames: the exact read-back must not depend on how fast the writer
  // thread runs (under TSan, next to another test, it fell 2 frames behind 16 slots). Losses at
  // full slots are WhatCannotBeRecordedIsCountedNotWaitedFor's.
  SensorRecorder recorder(dir, vio::firmware::recording_layout(test_config(), test_calibration()), recorder_config(48));
  NullSink sink;
  vio::firmware::SensorPipelineConfig config;
  config.tap = &recorder;
  config.steady_state_hook = &mark_rt_section;
  vio::rt::alloc_guard::reset_rt_section_counters();
  vio::firmware::SensorPipeline pipeline(imu, camera, sink, config);
  EXPECT_EQ(pipeline.start(), "");
  const std::int64_t deadline = vio::rt::monotonic_now_ns() + 30'000'000'000;
  while (!pipeline.finished() && vio::rt::monotonic_now_ns() < deadline) vio::rt::sleep_for_ns(5'000'000);
  EXPECT_TRUE(pipeline.finished());
  pipeline.stop();
  r.rt_allocations = vio::rt::alloc_guard::rt_section_allocations();
  r.recorder = recorder.finish();
  r.pipeline = pipeline.stats();
  return r;
}

TEST(SensorRecorder, RecordingFromTheFakesReadsBackExactly) {
  ASSERT_TRUE(vio::rt::alloc_guard::replacement_active());
  ScratchDir scratch("vio_recorder_test");
  const fs::path dir = scratch.path() / "rec";
  const Recorded r = record(dir);
  std::printf("pipeline: %llu IMU in, %llu frames in (%llu dropped); recorder: %llu IMU, %llu frames\n",
              static_cast<unsigned long long>(r.pipeline.imu_in), static_cast<unsigned long long>(r.pipeline.frames_in),
              static_cast<unsigned long long>(r.pipeline.frames_dropped),
              static_cast<unsigned long long>(r.recorder.imu_recorded),
              static_cast<unsigned long long>(r.recorder.frames_recorded));
  EXPECT_EQ(r.rt_allocations, 0U) << "the tap allocated on a reader thread";
  EXPECT_EQ(r.pipeline.imu_in, 400U);
  EXPECT_EQ(r.recorder.imu_recorded, 400U);
  EXPECT_EQ(r.recorder.imu_lost, 0U);
  EXPECT_GE(r.pipeline.frames_in, 30U);
  EXPECT_EQ(r.recorder.frames_recorded, r.pipeline.frames_in) << "every acquired frame";
  EXPECT_EQ(r.recorder.frames_lost + r.recorder.frames_unrecordable + r.recorder.rejected + r.recorder.write_errors, 0U);

  const vio::drivers::EurocDataset ds = vio::drivers::EurocDataset::open(dir);
  ASSERT_EQ(ds.imu().size(), 400U);
  for (std::size_t k = 0; k < ds.imu().size(); ++k) {
    const vio::hal::ImuSample want = imu_sample(r.t0, k);
    const auto& got = ds.imu()[k];
    ASSERT_EQ(got.t_ns, want.t_ns) << "sample " << k;
    for (std::size_t a = 0; a < 3; ++a) {
      ASSERT_EQ(got.gyro_rps[a], want.gyro_rps[a]) << "sample " << k << " gyro " << a;  // bit for bit
      ASSERT_EQ(got.accel_mps2[a], want.accel_mps2[a]) << "sample " << k << " accel " << a;
    }
  }
  ASSERT_EQ(ds.cam0().frames().size(), r.recorder.frames_recorded);
  EXPECT_EQ(ds.cam0().info().width_px, static_cast<int>(kWidth));
  EXPECT_EQ(ds.cam0().info().rate_hz, 20.0);
  EXPECT_EQ(ds.imu_info().rate_hz, 200.0);
  std::uint64_t mismatches = 0;
  std::int64_t last_t = INT64_MIN;
  for (std::size_t k = 0; k < ds.cam0().frames().size(); ++k) {
    const std::int64_t t = ds.cam0().frames()[k].t_ns;
    EXPECT_GT(t, last_t);
    last_t = t;
    const std::uint64_t seq = seq_of(t, r.t0);
    ASSERT_EQ(t, r.t0 + 2'500'000 + static_cast<std::int64_t>(seq) * 50'000'000) << "frame " << k << " at an unscheduled time";
    const cv::Mat img = ds.cam0().load_image(k);
    ASSERT_EQ(img.cols, static_cast<int>(kWidth));
    ASSERT_EQ(img.rows, static_cast<int>(kHeight));
    for (std::uint32_t y = 0; y < kHeight; ++y) {
      for (std::uint32_t x = 0; x < kWidth; ++x) {
        if (img.at<std::uint8_t>(static_cast<int>(y), static_cast<int>(x)) !=
            vio::drivers::FakeCamera::pattern_pixel(seq, x, y, kWidth)) {
          ++mismatches;
        }
      }
    }
  }
  EXPECT_EQ(mismatches, 0U) << "pixels differ from the frames the camera delivered";

  // The sensor.yaml files give the calibration back (as a replay without --config reads them).
  const vio::firmware::ReplayCalibration want = test_calibration();
  const vio::firmware::ReplayCalibration got = vio::firmware::resolve_replay_calibration(vio::firmware::FirmwareConfig{}, ds.mav0());
  EXPECT_EQ(got.cam0.model, want.cam0.model);
  EXPECT_EQ(got.cam0.width_px, want.cam0.width_px);
  EXPECT_DOUBLE_EQ(got.cam0.fx_px, want.cam0.fx_px);
  EXPECT_DOUBLE_EQ(got.cam0.fy_px, want.cam0.fy_px);
  EXPECT_DOUBLE_EQ(got.cam0.cx_px, want.cam0.cx_px);
  EXPECT_DOUBLE_EQ(got.cam0.cy_px, want.cam0.cy_px);
  for (std::size_t k = 0; k < 4; ++k) EXPECT_DOUBLE_EQ(got.cam0.distortion[k], want.cam0.distortion[k]);
  EXPECT_LT((got.cam0.T_i_c.matrix() - want.cam0.T_i_c.matrix()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_DOUBLE_EQ(got.imu.gyro_noise_density, want.imu.gyro_noise_density);
  EXPECT_DOUBLE_EQ(got.imu.gyro_random_walk, want.imu.gyro_random_walk);
  EXPECT_DOUBLE_EQ(got.imu.accel_noise_density, want.imu.accel_noise_density);
  EXPECT_DOUBLE_EQ(got.imu.accel_random_walk, want.imu.accel_random_walk);

  // A second recording into the same folder is refused: nothing recorded is ever overwritten.
  try {
    SensorRecorder again(dir, vio::firmware::recording_layout(test_config(), test_calibration()), recorder_config());
    ADD_FAILURE() << "a folder holding a recording was accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find(dir.string()), std::string::npos) << e.what();
  }
}

// The recording replays: vio-firmware --replay on it (no --config: calibration from its sensor.yaml)
// feeds every recorded sample and frame through the pipeline.
TEST(SensorRecorder, RecordingReplaysInVioFirmware) {
#ifdef VIO_CROSSCOMPILING
  GTEST_SKIP() << "cross build: the firmware binary is for the target";
#endif
  ScratchDir scratch("vio_recorder_test");
  const fs::path dir = scratch.path() / "rec";
  const Recorded r = record(dir);
  ASSERT_EQ(r.recorder.imu_recorded, 400U);
  const fs::path stats = scratch.path() / "stats.json";
  const fs::path err = scratch.path() / "err.txt";
  const std::string cmd = std::string("'") + VIO_FIRMWARE_BIN + "' --replay '" + dir.string() +
                          "' --speed max --quiet --stats-out '" + stats.string() + "' 2> '" + err.string() + "'";
  const int rc = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(rc)) << cmd;
  ASSERT_EQ(WEXITSTATUS(rc), 0) << read_file(err);
  const std::string json = read_file(stats);
  EXPECT_EQ(json_number(json, "imu_in"), 400.0) << json;
  EXPECT_EQ(json_number(json, "frames_in"), static_cast<double>(r.recorder.frames_recorded)) << json;
  EXPECT_EQ(json_number(json, "imu_dropped"), 0.0) << json;
  EXPECT_EQ(json_number(json, "poses_out") >= 0.0 && json_number(json, "epochs_out") == 400.0, true) << json;
}

vio::hal::Frame frame_of(const std::vector<std::uint8_t>& pixels, std::int64_t t_ns, std::uint32_t w, std::uint32_t h) {
  vio::hal::Frame f;
  f.info.t_ns = t_ns;
  f.info.width = w;
  f.info.height = h;
  f.info.stride_bytes = w;
  f.data = pixels.data();
  f.size_bytes = pixels.size();
  return f;
}

// Straight onto the tap, faster than any disk: with one slot the frames that find it taken are
// counted lost (the caller never waits); wrong sizes and non-increasing stamps are counted too, and
// what was recorded is intact.
TEST(SensorRecorder, WhatCannotBeRecordedIsCountedNotWaitedFor) {
  ScratchDir scratch("vio_recorder_test");
  const fs::path dir = scratch.path() / "rec";
  std::vector<std::uint8_t> pixels(kWidth * kHeight);
  for (std::size_t k = 0; k < pixels.size(); ++k) pixels[k] = static_cast<std::uint8_t>(k * 7U);
  std::vector<std::uint8_t> small(32 * 24, 1);
  SensorRecorder recorder(dir, vio::firmware::recording_layout(test_config(), test_calibration()), recorder_config(1));
  const std::int64_t t_call0 = vio::rt::monotonic_now_ns();
  for (int k = 0; k < 50; ++k) recorder.on_frame_acquired(frame_of(pixels, 1'000'000'000 + k * 1'000'000LL, kWidth, kHeight));
  const double calls_us = static_cast<double>(vio::rt::monotonic_now_ns() - t_call0) * 1e-3;
  recorder.on_frame_acquired(frame_of(small, 2'000'000'000, 32, 24));
  vio::hal::ImuSample s;
  s.t_ns = 5'000;
  recorder.on_imu_read(s);
  recorder.on_imu_read(s);  // the same stamp again
  s.t_ns = 4'000;
  recorder.on_imu_read(s);  // backwards
  s.t_ns = 6'000;
  recorder.on_imu_read(s);
  const vio::firmware::SensorRecorderStats st = recorder.finish();
  std::printf("50 frames onto a 1-slot recorder in %.0f us: %llu recorded, %llu lost\n", calls_us,
              static_cast<unsigned long long>(st.frames_recorded), static_cast<unsigned long long>(st.frames_lost));
  EXPECT_EQ(st.frames_recorded + st.frames_lost, 50U);
  EXPECT_GE(st.frames_recorded, 1U);
  EXPECT_GE(st.frames_lost, 1U) << "50 frames in " << calls_us << " us cannot all have been written through one slot";
  EXPECT_EQ(st.frames_unrecordable, 1U);
  EXPECT_EQ(st.imu_recorded, 2U);
  EXPECT_EQ(st.rejected, 2U);
  EXPECT_EQ(st.write_errors, 0U);
  const vio::drivers::EurocDataset ds = vio::drivers::EurocDataset::open(dir);
  ASSERT_EQ(ds.cam0().frames().size(), st.frames_recorded);
  const cv::Mat img = ds.cam0().load_image(0);
  EXPECT_EQ(std::memcmp(img.data, pixels.data(), pixels.size()), 0);
  ASSERT_EQ(ds.imu().size(), 2U);
  EXPECT_EQ(ds.imu()[0].t_ns, 5'000);
  EXPECT_EQ(ds.imu()[1].t_ns, 6'000);
}

}  // namespace
