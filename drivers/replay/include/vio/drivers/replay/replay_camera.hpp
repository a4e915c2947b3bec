#pragma once
// ReplayCamera: hal::Camera over one camera (cam0, cam1, ...) of an EurocDataset, paced by a shared
// ReplayClock.
//
// start() allocates an rt::BufferPool of buffer_count mono8 buffers of width*height bytes and starts
// an internal, non-real-time loader thread that decodes PNGs ahead of time into free buffers (OpenCV
// decoding allocates, so it must not happen in acquire()). acquire() hands out the oldest decoded
// frame once it is due and release() returns its buffer; both are lock-free and allocate nothing.
//
// Frames are grey8, width*height bytes, stride = width (images are decoded with IMREAD_GRAYSCALE,
// so a 16-bit PNG is reduced to its high byte by OpenCV). They carry the dataset's timestamps (EuRoC stamps are mid-exposure already) and seq = index of
// the frame among the camera's frames with an image, so a dropped frame shows as a seq gap.
//   * Paced mode: when frame k falls due and no buffer is free (the consumer holds them all or has
//     not taken the decoded frames), frame k is dropped and counted, as a real camera would.
//   * Max mode: lossless; the loader waits for a free buffer, and acquire() waits for the IMU
//     watermark of the clock (see replay_clock.hpp).
// A frame that cannot be decoded or has the wrong size is skipped, counted in stats().errors and
// its message kept in last_error(); the replay goes on.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "vio/drivers/replay/euroc_dataset.hpp"
#include "vio/drivers/replay/replay_clock.hpp"
#include "vio/hal/camera.hpp"
#include "vio/rt/buffer_pool.hpp"
#include "vio/rt/spsc_ring.hpp"

namespace vio::drivers {

struct ReplayCameraOptions {
  std::size_t camera = 0;           // 0 = cam0, 1 = cam1
  std::uint32_t buffer_count = 8;   // 2 .. kMaxBuffers
  static constexpr std::uint32_t kMaxBuffers = 64;
  // Deliver cam0 and cam1 as one stereo frame (FrameInfo::views = 2, cam1's image right after
  // cam0's in the buffer), pairing the images by timestamp. A cam0 frame without a cam1 image of
  // the same stamp is skipped and counted in stats().errors. Needs camera = 0 and a cam1.
  bool stereo = false;  // last: ReplayCameraOptions{camera, buffer_count} stays valid
};

class ReplayCamera final : public hal::Camera {
 public:
  // Claims a camera slot of the clock's watermark. Throws std::invalid_argument for a camera index
  // the dataset does not have or a buffer_count outside 2..kMaxBuffers. `clock` must outlive this.
  ReplayCamera(std::shared_ptr<const EurocDataset> dataset, ReplayClock& clock, const ReplayCameraOptions& options = {});
  ~ReplayCamera() override;
  ReplayCamera(const ReplayCamera&) = delete;
  ReplayCamera& operator=(const ReplayCamera&) = delete;

  [[nodiscard]] hal::IoStatus start() override;
  void stop() override;
  [[nodiscard]] hal::IoStatus acquire(hal::Frame& out, int64_t timeout_ns) override;
  void release(std::uint32_t buffer_index) override;
  [[nodiscard]] hal::CameraStats stats() const override;

  // Message of the last frame the loader had to skip (empty if none). Not real-time (copies).
  std::string last_error() const;

 private:
  struct Ready {
    std::uint32_t frame = 0;   // index into EurocCamera::frames()
    std::uint32_t buffer = 0;  // pool buffer holding the decoded image
  };
  static constexpr std::size_t kRingSize = ReplayCameraOptions::kMaxBuffers;

  void loader_main();
  void drain_ready();
  void set_error(const std::string& message);
  const EurocCamera& cam() const { return dataset_->camera(options_.camera); }
  static constexpr std::uint32_t kNoPair = UINT32_MAX;

  std::shared_ptr<const EurocDataset> dataset_;
  ReplayClock& clock_;
  ReplayCameraOptions options_;
  std::vector<std::uint32_t> pair_;  // stereo: cam1 frame of each cam0 frame (kNoPair: none)
  std::size_t slot_ = 0;

  std::unique_ptr<rt::BufferPool> pool_;
  std::unique_ptr<rt::SpscRing<Ready, kRingSize>> ready_;  // loader -> acquire()
  std::unique_ptr<std::atomic<bool>[]> held_;              // buffer is with the consumer
  std::thread loader_;
  std::size_t load_next_ = 0;  // next frame the loader decodes (loader thread, or control while stopped)

  std::atomic<bool> running_{false};
  std::atomic<bool> stop_loader_{false};
  std::atomic<bool> loader_done_{false};
  std::atomic<uint64_t> frames_{0};
  std::atomic<uint64_t> dropped_{0};
  std::atomic<uint64_t> errors_{0};

  mutable std::mutex error_mutex_;  // guards last_error_; loader and control threads only
  std::string last_error_;
};

}  // namespace vio::drivers
