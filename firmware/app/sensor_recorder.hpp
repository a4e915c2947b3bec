#pragma once
// SensorRecorder: `vio-firmware --record DIR`. A SensorTap on the pipeline's reader threads that
// records the live camera + IMU streams into a EuRoC/ASL dataset (drivers/replay EurocWriter), so a
// recording replays with `vio-firmware --replay DIR`.
//
// Real-time side (IMU and camera threads): an IMU sample goes into a ring; a frame is copied, row by
// row without the driver's row padding, into a free slot of a pool allocated here, and the slot goes
// into a ring, all before the driver's buffer is released. Nothing blocks, locks or allocates: a
// full ring or an empty pool loses the item and counts it (imu_lost, frames_lost), the pipeline
// never waits for the disk.
// Non-real-time side: a thread of its own (SCHED_OTHER) drains the rings into the EurocWriter (CSV
// rows, PNG images) and gives the slots back. finish() drains what is left, fsyncs and joins.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "vio/drivers/replay/euroc_writer.hpp"
#include "vio/firmware/sensor_tap.hpp"
#include "vio/hal/camera.hpp"
#include "vio/hal/imu.hpp"
#include "vio/rt/spsc_ring.hpp"

namespace vio::firmware {

struct SensorRecorderConfig {
  std::uint32_t width = 0;   // frames of another size are not recorded (counted unrecordable)
  std::uint32_t height = 0;
  hal::PixelFormat format = hal::PixelFormat::grey8;  // grey8 -> 8-bit PNG, y10/y16 -> 16-bit PNG
  std::size_t frame_slots = 16;  // frames copied but not yet written, 1..kMaxFrameSlots
  static constexpr std::size_t kMaxFrameSlots = 64;
};

struct SensorRecorderStats {
  std::uint64_t imu_recorded = 0;         // rows written to imu0/data.csv
  std::uint64_t imu_lost = 0;             // IMU ring full (the writer fell 20 s behind)
  std::uint64_t frames_recorded = 0;      // images written to cam0/data/
  std::uint64_t frames_lost = 0;          // every slot still waiting for the disk
  std::uint64_t frames_unrecordable = 0;  // size or pixel format not the configured one, or short
  std::uint64_t rejected = 0;             // timestamps not increasing (EuRoC readers require it)
  std::uint64_t write_errors = 0;         // the writer failed (disk full, ...): first_error says why
  std::string first_error;                // filled by finish()
};

class SensorRecorder final : public SensorTap {
 public:
  // Creates the dataset folder (EurocWriter::create: refuses a folder that already holds a
  // recording; throws EurocFormatError / std::filesystem_error naming it), allocates the frame pool
  // and starts the writer thread. Throws std::invalid_argument for a bad configuration.
  SensorRecorder(const std::filesystem::path& dir, const drivers::EurocWriterLayout& layout,
                 const SensorRecorderConfig& config);
  ~SensorRecorder() override;  // finish()
  SensorRecorder(const SensorRecorder&) = delete;
  SensorRecorder& operator=(const SensorRecorder&) = delete;

  void on_imu_read(const hal::ImuSample& sample) noexcept override;
  void on_frame_acquired(const hal::Frame& frame) noexcept override;

  // Call after the producers stopped (SensorPipeline::stop()): writes everything queued, fsyncs,
  // joins the writer thread. Idempotent.
  SensorRecorderStats finish();
  // Counters so far (any thread); first_error only after finish().
  SensorRecorderStats stats() const;
  const std::filesystem::path& mav0() const noexcept { return writer_->mav0(); }

 private:
  struct QueuedFrame {
    std::uint32_t slot = 0;
    std::int64_t t_ns = 0;
  };
  using Counter = std::atomic<std::uint64_t>;
  void writer_main() noexcept;
  bool drain_once() noexcept;  // true when it wrote or skipped something
  void note_error(const char* what) noexcept;

  std::unique_ptr<drivers::EurocWriter> writer_;
  SensorRecorderConfig config_;
  std::size_t row_bytes_ = 0;
  std::vector<std::unique_ptr<std::uint8_t[]>> slots_;
  rt::SpscRing<hal::ImuSample, 4096> imu_;  // 20 s at 200 Hz
  rt::SpscRing<QueuedFrame, SensorRecorderConfig::kMaxFrameSlots> frames_;  // camera -> writer
  rt::SpscRing<std::uint32_t, SensorRecorderConfig::kMaxFrameSlots> free_;  // writer -> camera
  std::atomic<bool> stop_{false};
  bool finished_ = false;
  std::thread thread_;
  // Writer-thread state.
  std::int64_t last_imu_t_ns_ = INT64_MIN;
  std::int64_t last_frame_t_ns_ = INT64_MIN;
  std::string first_error_;
  Counter imu_recorded_{0}, imu_lost_{0}, frames_recorded_{0}, frames_lost_{0}, frames_unrecordable_{0},
      rejected_{0}, write_errors_{0};
};

}  // namespace vio::firmware
