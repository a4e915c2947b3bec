#pragma once
// SensorPipeline: the real-time threads between the drivers and the estimator.
//
//   [imu thread]    hal::Imu::read    --SpscRing<ImuSample>-->  [estimator thread] -> SampleSink
//   [camera thread] hal::Camera::acquire --SpscRing<QueuedFrame>-->  (merged: a frame after the IMU covering it)
//   [imu thread]    (the same samples) --SpscRing<QueuedImu>-->  [publisher thread] -> ImuObserver
//
// With a FrameStage (config.frame_stage; the visual front end) a front-end thread sits between the
// camera ring and the estimator: it takes each frame once the IMU (a third ring) covers it, runs the
// stage on it, gives the buffer back to the driver and hands the stage's result slot on; the
// estimator merges those results with the IMU instead of frames (frame_stage.hpp).
//
// An optional SensorTap (config.tap; the --record recorder) sees every sample and frame on the
// reader threads before their hand-off.
// Hand-offs go only through the lock-free rings; nothing on these threads allocates, locks or does
// I/O after start (the readers block only inside their driver's read/acquire, with a timeout).
// Lossless mode (a replay at maximum speed) makes a reader wait for ring space instead of dropping;
// live sensors never wait: a full ring drops the newest item and counts it.
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "vio/firmware/frame_stage.hpp"
#include "vio/firmware/imu_observer.hpp"
#include "vio/firmware/sample_sink.hpp"
#include "vio/firmware/sensor_tap.hpp"
#include "vio/hal/camera.hpp"
#include "vio/hal/imu.hpp"
#include "vio/rt/latency_histogram.hpp"
#include "vio/rt/rt_thread.hpp"

namespace vio::firmware {

struct SensorPipelineConfig {
  // Stacks: locked whole under mlockall, so sized to use plus headroom rather than glibc's 8 MiB.
  // Measured on the corridor replay with the process unlocked (touched pages of each stack): the
  // readers and the publisher under 80 KiB, the estimator under 280 KiB (its 256 KiB pre-fault
  // included).
  rt::RtThreadConfig imu_thread{"vio-imu", 0, -1, 64, 256};
  rt::RtThreadConfig camera_thread{"vio-camera", 0, -1, 64, 256};
  rt::RtThreadConfig estimator_thread{"vio-estimator", 0, -1, 256, 1024};
  rt::RtThreadConfig publisher_thread{"vio-publisher", 0, -1, 64, 256};
  rt::RtThreadConfig frontend_thread{"vio-frontend", 0, -1, 256, 1024};
  // Optional: per-frame work on the front-end thread (not owned; outlives the pipeline's threads).
  // Null: frames go to SampleSink::on_frame on the estimator thread.
  FrameStage* frame_stage = nullptr;
  bool lossless = false;  // wait for ring space instead of dropping (replay at max speed)
  // Optional: sees every IMU sample and frame on the reader threads before the hand-off (a
  // recording); not owned, must outlive the pipeline's threads.
  SensorTap* tap = nullptr;
  // Test instrumentation: called on each pipeline thread with true when it enters its steady-state
  // loop and false when it leaves it (the allocation-guard tests mark real-time sections with it).
  void (*steady_state_hook)(bool entering) = nullptr;
};

struct ThreadCpu {
  std::string name;
  double cpu_s = 0.0;
};

// Liveness of one pipeline thread, for the health thread's systemd watchdog: loops counts the
// iterations of its steady-state loop, idle ones included (a thread that cycles is not hung; one
// stuck in a driver call or a spin does not count up), exited says it left the loop (its source
// ended or stop() was called), after which a still counter is no fault.
struct ThreadProgress {
  std::string name;
  std::uint64_t loops = 0;
  bool exited = false;
};

struct SensorPipelineStats {
  std::uint64_t imu_in = 0;            // samples read from the driver
  std::uint64_t imu_dropped = 0;       // lost in the driver (sequence gaps) or at a full ring
  std::uint64_t frames_in = 0;         // frames acquired from the driver
  std::uint64_t frames_dropped = 0;    // lost in the driver or at a full ring
  std::uint64_t frames_processed = 0;  // frames handed to the sink
  std::uint64_t imu_processed = 0;     // samples handed to the sink
  std::uint64_t imu_published = 0;     // samples handed to the publisher (ImuObserver)
  std::uint64_t imu_publish_dropped = 0;  // lost at the publisher's full ring
  std::uint64_t out_of_order = 0;      // items older than what the sink already had, discarded
  std::vector<ThreadCpu> thread_cpu;   // filled once the threads have ended
  std::vector<std::string> thread_reports;
};

class SensorPipeline {
 public:
  // publisher may be null: then no publisher thread runs.
  SensorPipeline(hal::Imu& imu, hal::Camera& camera, SampleSink& sink, SensorPipelineConfig config,
                 ImuObserver* publisher = nullptr);
  ~SensorPipeline();
  SensorPipeline(const SensorPipeline&) = delete;
  SensorPipeline& operator=(const SensorPipeline&) = delete;

  // Starts the threads, then the drivers. Returns an empty string, or why it could not start.
  std::string start();
  // True once both sources reported end_of_stream and everything was handed to the sink (and to
  // the publisher, when there is one).
  bool finished() const noexcept { return finished_.load(std::memory_order_acquire); }
  // Stops the threads and the drivers and joins. Idempotent.
  void stop();

  SensorPipelineStats stats() const;
  // One entry per started thread (estimator, imu, camera, publisher); for a non-RT reader.
  std::vector<ThreadProgress> progress() const;
  // CLOCK_MONOTONIC from a frame's acquire() to its hand-off to the sink (ring + merge wait).
  const rt::LatencyHistogram& frame_handoff_ns() const noexcept { return frame_handoff_ns_; }
  // Time spent on a frame: the sink's on_frame(), or the stage's process() plus the sink's
  // on_frame_result() with a frame stage.
  const rt::LatencyHistogram& frame_processing_ns() const noexcept { return frame_processing_ns_; }
  // The same as CPU time of the threads doing it (CLOCK_THREAD_CPUTIME_ID): the cost of a frame on
  // one core, which the wall time above overstates whenever a core is shared.
  const rt::LatencyHistogram& frame_cpu_ns() const noexcept { return frame_cpu_ns_; }
  // The frame stage's part of it (wall), when there is a stage.
  const rt::LatencyHistogram& frame_stage_ns() const noexcept { return frame_stage_ns_; }

 private:
  struct Rings;
  void imu_main(rt::StopToken stop);
  void camera_main(rt::StopToken stop);
  void estimator_main(rt::StopToken stop);
  void publisher_main(rt::StopToken stop);
  void frontend_main(rt::StopToken stop);
  bool wait_for_go(rt::StopToken stop) noexcept;
  void wake_publisher() noexcept;
  bool thread_runs(std::size_t kind) const noexcept;  // kind: index of cpu_ns_ and friends
  const std::string& thread_name(std::size_t kind) const noexcept;
  template <class Ring, class T>
  void push_or_count(Ring& ring, const T& v, std::atomic<std::uint64_t>& dropped, rt::StopToken stop);

  hal::Imu& imu_;
  hal::Camera& camera_;
  SampleSink& sink_;
  ImuObserver* publisher_;
  SensorPipelineConfig config_;
  std::unique_ptr<Rings> rings_;
  std::vector<rt::RtThread> threads_;

  std::atomic<bool> imu_done_{false};
  std::atomic<bool> camera_done_{false};
  std::atomic<std::size_t> threads_ready_{0};
  std::atomic<bool> go_{false};
  bool drivers_started_ = false;
  std::atomic<bool> publisher_done_{false};
  std::atomic<bool> finished_{false};
  std::atomic<std::uint64_t> imu_in_{0}, imu_ring_dropped_{0}, frames_in_{0}, frames_ring_dropped_{0};
  std::atomic<std::uint64_t> frames_processed_{0}, imu_processed_{0}, out_of_order_{0};
  std::atomic<std::uint64_t> imu_published_{0}, imu_publish_dropped_{0};
  // Bumped by the IMU thread after each push to the publisher's ring (and at its end, and by stop());
  // the idle publisher waits on it (std::atomic::wait: a futex on Linux).
  std::atomic<std::uint32_t> publish_seq_{0};
  // Per thread: estimator, imu, camera, publisher, frontend.
  static constexpr std::size_t kThreadKinds = 5;
  std::atomic<std::int64_t> cpu_ns_[kThreadKinds]{};
  std::atomic<std::uint64_t> loops_[kThreadKinds]{};
  std::atomic<bool> exited_[kThreadKinds]{};
  std::atomic<bool> frontend_done_{false};  // the front-end thread has handed on its last result
  std::atomic<std::int64_t> stage_front_t_ns_{INT64_MAX};  // the frame the front end has next, if any
  // Lossless mode: the estimator's progress, which the publisher does not overtake.
  std::atomic<std::int64_t> estimator_imu_t_ns_{INT64_MIN};
  std::atomic<bool> estimator_drained_{false};
  rt::LatencyHistogram frame_handoff_ns_;
  rt::LatencyHistogram frame_processing_ns_;
  rt::LatencyHistogram frame_cpu_ns_;
  rt::LatencyHistogram frame_stage_ns_;
};

}  // namespace vio::firmware
