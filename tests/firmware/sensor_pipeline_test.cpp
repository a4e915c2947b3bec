// SensorPipeline over the fake drivers: ordered hand-off (each frame after the IMU covering it), exact accounting of every sample and
// frame, drops counted (not lost silently) when the consumer is slow, and no allocation on the
// pipeline threads in steady state.
#include "vio/firmware/sensor_pipeline.hpp"

#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <cstdint>
#include <optional>

#include "vio/drivers/fake_camera.hpp"
#include "vio/drivers/fake_imu.hpp"
#include "vio/hal/clock.hpp"
#include "vio/rt/alloc_guard.hpp"
#include "vio/rt/clock.hpp"

namespace {

using vio::firmware::SensorPipeline;
using vio::firmware::SensorPipelineConfig;

class MonotonicTestClock final : public vio::hal::Clock {
 public:
  std::int64_t now_ns() const override { return vio::rt::monotonic_now_ns(); }
  void sleep_until_ns(std::int64_t t_ns) override { vio::rt::sleep_until_ns(t_ns); }
};

// Records the merged stream into a preallocated log (no allocation in on_imu/on_frame).
class LoggingSink final : public vio::firmware::SampleSink {
 public:
  struct Entry {
    std::int64_t t_ns;
    bool is_frame;
  };
  void on_imu(const vio::hal::ImuSample& s) noexcept override { add({s.t_ns, false}); }
  void on_frame(const vio::hal::Frame& f) noexcept override {
    add({f.info.t_ns, true});
    if (frame_delay_ns > 0) vio::rt::sleep_for_ns(frame_delay_ns);
  }
  std::size_t size() const { return n_; }
  const Entry& operator[](std::size_t k) const { return log_[k]; }
  std::int64_t frame_delay_ns = 0;

 private:
  void add(Entry e) noexcept {
    if (n_ < log_.size()) log_[n_++] = e;
  }
  std::array<Entry, 8192> log_{};
  std::size_t n_ = 0;
};

// The publisher's feed: counts samples and checks their order (allocation-free).
class OrderCheckingObserver final : public vio::firmware::ImuObserver {
 public:
  void on_imu(const vio::hal::ImuSample& s, std::int64_t read_mono_ns) noexcept override {
    if (s.t_ns <= last_t_ns_ || read_mono_ns <= 0) ++bad_;
    last_t_ns_ = s.t_ns;
    ++count_;
  }
  std::uint64_t count_ = 0;
  std::uint64_t bad_ = 0;

 private:
  std::int64_t last_t_ns_ = INT64_MIN;
};

void run_until_finished(SensorPipeline& p, std::int64_t budget_ns) {
  const std::int64_t deadline = vio::rt::monotonic_now_ns() + budget_ns;
  while (!p.finished() && vio::rt::monotonic_now_ns() < deadline) vio::rt::sleep_for_ns(5'000'000);
}

thread_local std::optional<vio::rt::alloc_guard::ScopedRtSection> t_section;
void mark_rt_section(bool entering) {
  if (entering) t_section.emplace();
  else t_section.reset();
}

TEST(SensorPipeline, MergesByTimeAndAccountsForEverything) {
  ASSERT_TRUE(vio::rt::alloc_guard::replacement_active());
  MonotonicTestClock clock;
  // Far enough ahead that the threads and drivers are up before the first sample falls due (the fake
  // camera skips, uncounted, frames that fall due while it is stopped, as V4L2 does).
  const std::int64_t t0 = clock.now_ns() + 500'000'000;
  vio::drivers::FakeImu imu(clock, vio::drivers::FakeImu::stationary(t0, 5'000'000, 200));  // 1 s, 200 Hz
  vio::drivers::FakeCameraConfig cc;
  for (int k = 0; k < 20; ++k) cc.schedule_t_ns.push_back(t0 + 2'500'000 + k * 50'000'000LL);  // 20 Hz
  cc.latency_ns = 3'000'000;
  vio::drivers::FakeCamera camera(clock, cc);
  LoggingSink sink;
  SensorPipelineConfig config;
  config.steady_state_hook = &mark_rt_section;
  vio::rt::alloc_guard::reset_rt_section_counters();
  OrderCheckingObserver observer;
  SensorPipeline pipeline(imu, camera, sink, config, &observer);
  ASSERT_EQ(pipeline.start(), "");
  run_until_finished(pipeline, 30'000'000'000);
  ASSERT_TRUE(pipeline.finished());
  pipeline.stop();

  const auto st = pipeline.stats();
  EXPECT_EQ(st.imu_in, 200U);
  EXPECT_EQ(st.imu_processed, 200U);
  EXPECT_EQ(st.imu_dropped, 0U);
  EXPECT_EQ(st.imu_published, 200U);
  EXPECT_EQ(observer.count_, 200U);
  EXPECT_EQ(observer.bad_, 0U) << "publisher feed out of order or without a read time";
  // Every scheduled frame is either handed on or counted as dropped; none vanishes.
  EXPECT_EQ(st.frames_processed + st.frames_dropped, 20U);
  EXPECT_EQ(st.frames_in, st.frames_processed);
  EXPECT_GE(st.frames_processed, 1U);
  EXPECT_EQ(st.out_of_order, 0U);
  ASSERT_EQ(sink.size(), st.imu_processed + st.frames_processed);
  // Each stream in strictly increasing time, and every frame comes after the IMU has covered its
  // time (a sample at or after t_frame was handed on first). IMU samples are not held back for a
  // frame still in flight (camera latency), so a frame may follow IMU samples newer than itself.
  std::int64_t last_imu = INT64_MIN;
  std::int64_t last_frame = INT64_MIN;
  for (std::size_t k = 0; k < sink.size(); ++k) {
    if (sink[k].is_frame) {
      EXPECT_GT(sink[k].t_ns, last_frame) << "entry " << k;
      EXPECT_GE(last_imu, sink[k].t_ns) << "frame at entry " << k << " before the IMU covered it";
      last_frame = sink[k].t_ns;
    } else {
      EXPECT_GT(sink[k].t_ns, last_imu) << "entry " << k;
      last_imu = sink[k].t_ns;
    }
  }
  EXPECT_EQ(vio::rt::alloc_guard::rt_section_allocations(), 0U)
      << "a pipeline thread allocated in its steady-state loop";
}

TEST(SensorPipeline, SlowConsumerDropsAreCountedNotLost) {
  MonotonicTestClock clock;
  const std::int64_t t0 = clock.now_ns() + 500'000'000;
  vio::drivers::FakeImu imu(clock, vio::drivers::FakeImu::stationary(t0, 5'000'000, 100));
  vio::drivers::FakeCameraConfig cc;
  for (int k = 0; k < 100; ++k) cc.schedule_t_ns.push_back(t0 + k * 5'000'000LL);  // 200 Hz frames
  cc.buffer_count = 64;
  vio::drivers::FakeCamera camera(clock, cc);
  LoggingSink sink;
  sink.frame_delay_ns = 20'000'000;  // 50 frames/s consumer against 200 frames/s
  SensorPipeline pipeline(imu, camera, sink, SensorPipelineConfig{});
  ASSERT_EQ(pipeline.start(), "");
  run_until_finished(pipeline, 60'000'000'000);
  ASSERT_TRUE(pipeline.finished());
  pipeline.stop();
  const auto st = pipeline.stats();
  EXPECT_EQ(st.frames_processed + st.frames_dropped, 100U);
  EXPECT_GT(st.frames_dropped, 0U) << "a 4x too slow consumer must cause counted drops";
  EXPECT_EQ(st.imu_processed, 100U);
}

// A frame stage that records, into its result slot, the frame's time and the newest IMU sample it
// had when it processed the frame (allocation-free).
class RecordingStage final : public vio::firmware::FrameStage {
 public:
  struct Result {
    std::int64_t frame_t_ns = 0;
    std::int64_t imu_t_ns = INT64_MIN;
  };
  std::size_t slot_count() const noexcept override { return results_.size(); }
  void on_imu(const vio::hal::ImuSample& s) noexcept override { last_imu_t_ns_ = s.t_ns; }
  void process(const vio::hal::Frame& f, std::size_t slot) noexcept override {
    results_[slot] = {f.info.t_ns, last_imu_t_ns_};
    if (delay_ns > 0) vio::rt::sleep_for_ns(delay_ns);
  }
  const Result& result(std::size_t slot) const { return results_[slot]; }
  std::int64_t delay_ns = 0;

 private:
  std::array<Result, 3> results_{};
  std::int64_t last_imu_t_ns_ = INT64_MIN;
};

// The estimator side of a staged pipeline: checks each result against its slot and its IMU cover.
class StagedSink final : public vio::firmware::SampleSink {
 public:
  explicit StagedSink(const RecordingStage& stage) : stage_(stage) {}
  void on_imu(const vio::hal::ImuSample& s) noexcept override {
    if (s.t_ns <= last_imu_t_ns_) ++bad;
    last_imu_t_ns_ = s.t_ns;
  }
  void on_frame(const vio::hal::Frame&) noexcept override { ++frames_direct; }
  void on_frame_result(std::int64_t t_ns, std::size_t slot) noexcept override {
    const RecordingStage::Result& r = stage_.result(slot);
    if (r.frame_t_ns != t_ns || t_ns <= last_frame_t_ns_) ++bad;
    if (r.imu_t_ns < t_ns) ++stage_uncovered;   // the stage ran before its IMU covered the frame
    if (last_imu_t_ns_ < t_ns) ++sink_uncovered;
    // The estimator holds its IMU at a frame the front end is processing (a sink never runs ahead
    // of frames in processing): without that hold the IMU would be the stage's 30 ms ahead here.
    if (last_imu_t_ns_ > t_ns + 15'000'000) ++ran_ahead;
    last_frame_t_ns_ = t_ns;
    ++results;
  }
  std::uint64_t results = 0, frames_direct = 0, bad = 0, stage_uncovered = 0, sink_uncovered = 0, ran_ahead = 0;

 private:
  const RecordingStage& stage_;
  std::int64_t last_imu_t_ns_ = INT64_MIN;
  std::int64_t last_frame_t_ns_ = INT64_MIN;
};

TEST(SensorPipeline, FrameStageRunsOnItsOwnThreadBetweenCameraAndEstimator) {
  ASSERT_TRUE(vio::rt::alloc_guard::replacement_active());
  MonotonicTestClock clock;
  const std::int64_t t0 = clock.now_ns() + 500'000'000;
  vio::drivers::FakeImu imu(clock, vio::drivers::FakeImu::stationary(t0, 5'000'000, 200));  // 1 s, 200 Hz
  vio::drivers::FakeCameraConfig cc;
  for (int k = 0; k < 20; ++k) cc.schedule_t_ns.push_back(t0 + 2'500'000 + k * 50'000'000LL);  // 20 Hz
  cc.latency_ns = 3'000'000;
  vio::drivers::FakeCamera camera(clock, cc);
  RecordingStage stage;
  stage.delay_ns = 30'000'000;  // the front end's work: the estimator must wait for it, not pass it
  StagedSink sink(stage);
  SensorPipelineConfig config;
  config.frame_stage = &stage;
  config.steady_state_hook = &mark_rt_section;
  vio::rt::alloc_guard::reset_rt_section_counters();
  SensorPipeline pipeline(imu, camera, sink, config);
  ASSERT_EQ(pipeline.start(), "");
  bool saw_frontend = false;
  for (const auto& t : pipeline.progress()) saw_frontend |= t.name == "vio-frontend";
  run_until_finished(pipeline, 30'000'000'000);
  ASSERT_TRUE(pipeline.finished());
  pipeline.stop();

  const auto st = pipeline.stats();
  EXPECT_TRUE(saw_frontend) << "the watchdog's progress list must include the front-end thread";
  EXPECT_EQ(st.imu_processed, 200U);
  EXPECT_EQ(st.frames_processed + st.frames_dropped, 20U);
  EXPECT_GE(st.frames_processed, 15U);
  EXPECT_EQ(sink.results, st.frames_processed);
  EXPECT_EQ(sink.frames_direct, 0U) << "with a stage, frames reach the sink only as results";
  EXPECT_EQ(sink.bad, 0U) << "a result out of order or not matching its slot";
  EXPECT_EQ(sink.stage_uncovered, 0U);
  EXPECT_EQ(sink.sink_uncovered, 0U);
  // A frame the front end has not yet seen (still in the camera thread, or the front-end thread
  // kept off the CPU on a loaded machine) does not hold the IMU, so a rare exception is allowed;
  // without the hold every frame would be one.
  EXPECT_LE(sink.ran_ahead, st.frames_processed / 4);
  EXPECT_EQ(pipeline.frame_stage_ns().summary().count, st.frames_processed);
  EXPECT_GE(pipeline.frame_stage_ns().summary().p50, 30'000'000);
  bool cpu_listed = false;
  for (const auto& t : st.thread_cpu) cpu_listed |= t.name == "vio-frontend";
  EXPECT_TRUE(cpu_listed);
  EXPECT_EQ(vio::rt::alloc_guard::rt_section_allocations(), 0U)
      << "a pipeline thread allocated in its steady-state loop";
}

TEST(SensorPipeline, SlowFrameStageDropsAreCountedNotLost) {
  MonotonicTestClock clock;
  const std::int64_t t0 = clock.now_ns() + 500'000'000;
  vio::drivers::FakeImu imu(clock, vio::drivers::FakeImu::stationary(t0, 5'000'000, 100));
  vio::drivers::FakeCameraConfig cc;
  for (int k = 0; k < 100; ++k) cc.schedule_t_ns.push_back(t0 + k * 5'000'000LL);  // 200 Hz frames
  cc.buffer_count = 64;
  vio::drivers::FakeCamera camera(clock, cc);
  RecordingStage stage;
  stage.delay_ns = 20'000'000;
  StagedSink sink(stage);
  SensorPipelineConfig config;
  config.frame_stage = &stage;
  SensorPipeline pipeline(imu, camera, sink, config);
  ASSERT_EQ(pipeline.start(), "");
  run_until_finished(pipeline, 60'000'000'000);
  ASSERT_TRUE(pipeline.finished());
  pipeline.stop();
  const auto st = pipeline.stats();
  EXPECT_EQ(st.frames_processed + st.frames_dropped, 100U);
  EXPECT_GT(st.frames_dropped, 0U) << "a 4x too slow front end must cause counted drops";
  EXPECT_EQ(sink.results, st.frames_processed);
  EXPECT_EQ(sink.bad, 0U);
  EXPECT_EQ(st.imu_processed, 100U);
}

}  // namespace
