#pragma once
// ReplayImu: hal::Imu over the imu0 rows of an EurocDataset, paced by a shared ReplayClock.
// Samples carry the dataset's own timestamps (t_ns from data.csv) and seq = row index, so a replay
// is bit-identical to the recording whatever the speed. The rows are in memory (loaded at open(),
// 56 bytes per sample: 1 h at 200 Hz is 40 MB), so read() does no I/O and allocates nothing.
// Paced mode hands out every sample whose time is due; a consumer that falls behind gets the
// backlog in later reads (no FIFO overflow is simulated, so IMU replay is always lossless).
// Rows the reader skipped for their timestamps (EurocBadTimestamp::skip: a faulty recording) are
// counted in stats().rejected as the replay passes their place in the file, as a driver counts the
// samples it discards; seq stays the index among the accepted rows (a skipped row is not a loss).
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>

#include "vio/drivers/replay/euroc_dataset.hpp"
#include "vio/drivers/replay/replay_clock.hpp"
#include "vio/hal/imu.hpp"

namespace vio::drivers {

class ReplayImu final : public hal::Imu {
 public:
  // Registers with the clock's watermark at once, so cameras of the same clock wait for this IMU
  // in max mode from the start. `clock` must outlive this object.
  ReplayImu(std::shared_ptr<const EurocDataset> dataset, ReplayClock& clock);
  ~ReplayImu() override;
  ReplayImu(const ReplayImu&) = delete;
  ReplayImu& operator=(const ReplayImu&) = delete;

  // Anchors the clock (first reader to start) and resumes where a previous stop() left off.
  [[nodiscard]] hal::IoStatus start() override;
  // Stops and releases the watermark so cameras no longer wait for this IMU.
  void stop() override;
  [[nodiscard]] hal::IoStatus read(std::span<hal::ImuSample> out, std::size_t& n_out, int64_t timeout_ns) override;
  [[nodiscard]] hal::ImuStats stats() const override;

 private:
  void publish_complete();
  void count_skipped_rows();

  std::shared_ptr<const EurocDataset> dataset_;
  ReplayClock& clock_;
  std::atomic<bool> running_{false};
  std::size_t next_ = 0;  // next row to hand out (reader thread only)
  // Max mode: the camera's next frame as last seen, and since when (reader thread only).
  int64_t stalled_camera_next_ns_ = INT64_MIN;
  int64_t stalled_since_ns_ = 0;
  std::size_t skipped_next_ = 0;  // next entry of imu_csv_report().skipped_before_row (reader thread)
  std::atomic<uint64_t> samples_{0};
  std::atomic<uint64_t> rejected_{0};
};

}  // namespace vio::drivers
