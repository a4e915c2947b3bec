#pragma once
// V4l2Camera: hal::Camera on a Linux V4L2 capture device, through the VIDIOC_* ioctls directly
// (no libv4l: it would convert formats behind our back and copy).
//
// start(): opens the device by path or /dev/v4l/by-id name (device_path.hpp), checks
// VIDIOC_QUERYCAP for video capture + streaming I/O, sets the configured size and format
// (VIDIOC_S_FMT, read back with VIDIOC_G_FMT) and frame rate (VIDIOC_S_PARM) and fails naming what
// the device gave when that is not what was asked (v4l2_format.hpp), applies the controls,
// requests buffer_count mmap buffers (VIDIOC_REQBUFS), checks their timestamps are
// CLOCK_MONOTONIC (VIDIOC_QUERYBUF flags), maps and queues them and starts streaming.
//
// acquire(): non-blocking VIDIOC_DQBUF, poll() while nothing is ready. GREY frames are handed on
// in place: Frame::data points into the mmap'ed kernel buffer, Frame::buffer_index is the V4L2
// buffer index, and release() gives it back (VIDIOC_QBUF). YUYV, Y10 and Y16 are converted to grey8
// (grey_conversion.hpp) into a buffer preallocated per V4L2 buffer: one copy, counted in
// conversions; with convert_to_grey8 false they are handed on in place in their own format.
//
// Timestamps: buffers must carry V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC; the stamp (start of exposure or
// end of frame, V4L2_BUF_FLAG_TSTAMP_SRC_*) is moved to mid-exposure with the exposure time
// (V4L2_CID_EXPOSURE_ABSOLUTE read back after every change, else nominal_exposure_us) and the
// configured readout time (frame_timestamp.hpp). Under auto exposure the device changes the
// exposure on its own: the last value read back is used (refresh_exposure() reads it again).
// Dropped frames come from gaps in v4l2_buffer::sequence (sequence_tracker.hpp).
//
// Controls: V4L2_CID_EXPOSURE_AUTO, _EXPOSURE_ABSOLUTE (100 us units), _AUTOGAIN and _GAIN (else
// _ANALOGUE_GAIN), each applied at start when configured; a control the device lacks is skipped
// and said so in controls() (manual exposure matters for VIO: motion blur and exposure-dependent
// timestamps; a camera without it is still usable, with a known bias).
//
// External trigger: there is no standard V4L2 control for it; sensor drivers that support it
// expose a private one (e.g. a "trigger_mode" or "frame sync" control), given here as
// trigger_control_id/value and set at start. In trigger mode the exposure starts at the trigger
// edge, so the trigger instant recorded by hal::GpioOutput::set() is the better start-of-exposure;
// external_trigger marks the frames' source for that pairing (done by the firmware, which owns both
// drivers), this driver still stamps frames from the buffer.
//
// Device failures: ENODEV/ENXIO/EIO and the like during streaming (v4l2_error.hpp) close the device
// and reopen it on later acquire() calls with bounded back-off (reopen_backoff.hpp); frames still
// held by the consumer stay valid (their mappings are kept until release(); V4L2 allows a mapping to
// outlive its descriptor) and their buffer index is only queued again once released, so an index is
// never held twice. The frame counter continues across reopens.
//
// Threads (hal::Camera): start()/stop()/controls from a control thread, never while acquire() runs;
// acquire() from one capture thread; release() from one thread, which may differ from the capture
// thread: it only marks the buffer and wakes the capture thread (eventfd), which does the QBUF, so
// every ioctl on the device runs on the capture or control thread. stats() from any thread.
// acquire() and release() allocate nothing, also when reopening.
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "vio/drivers/v4l2/frame_timestamp.hpp"
#include "vio/drivers/v4l2/reopen_backoff.hpp"
#include "vio/drivers/v4l2/sequence_tracker.hpp"
#include "vio/drivers/v4l2/v4l2_device_ops.hpp"
#include "vio/drivers/v4l2/v4l2_format.hpp"
#include "vio/hal/camera.hpp"

struct v4l2_buffer;  // linux/videodev2.h

namespace vio::drivers {

enum class ControlMode : std::uint8_t { leave, off, on };  // for the auto controls

struct V4l2CameraConfig {
  std::string device = "/dev/video0";  // path, "videoN", or a /dev/v4l/by-id name
  std::uint32_t width = 640;
  std::uint32_t height = 480;
  hal::PixelFormat format = hal::PixelFormat::grey8;
  double fps = 30.0;              // 0: leave the device's rate (read back into frame_rate_fps())
  double fps_tolerance = 0.01;    // relative; 59.94 for 60 passes
  std::uint32_t buffer_count = 4; // 2..32 (VIDEO_MAX_FRAME); the device may give fewer (>= 2 kept)
  bool convert_to_grey8 = true;   // YUYV/Y10/Y16 -> grey8 copy; false: hand on the native format

  ControlMode auto_exposure = ControlMode::leave;  // V4L2_CID_EXPOSURE_AUTO (off = manual)
  std::int32_t exposure_us = 0;     // > 0: V4L2_CID_EXPOSURE_ABSOLUTE at start (implies manual)
  ControlMode auto_gain = ControlMode::leave;      // V4L2_CID_AUTOGAIN
  float gain = 0.0F;                // > 0: analogue gain at start (1 = unity; implies auto_gain off)
  std::int32_t gain_raw_unity = 0;  // control value meaning unity gain (datasheet); 0: the control's
                                    // minimum, or 1 when that is 0
  std::int32_t nominal_exposure_us = 0;  // exposure assumed when the device has no exposure control

  std::int64_t readout_ns = 0;      // first to last row; 0: unknown (see frame_timestamp.hpp)
  bool rolling_shutter = false;

  bool external_trigger = false;        // sensor-specific, see above
  std::uint32_t trigger_control_id = 0; // 0: no control to set
  std::int32_t trigger_control_value = 1;

  std::int64_t reopen_backoff_min_ns = 50'000'000;     // first reopen attempt after a loss
  std::int64_t reopen_backoff_max_ns = 2'000'000'000;  // longest wait between attempts
  std::uint32_t max_reopen_attempts = 0;               // failures in a row before giving up; 0: never
};

// Everything the camera counts; the hal::CameraStats fields first, then the driver's own.
struct V4l2CameraStats {
  hal::CameraStats hal;                   // frames, dropped (seq gaps), errors (sum of the bad), reopens
  std::uint64_t conversions = 0;          // frames copied into grey8 (YUYV/Y10/Y16)
  std::uint64_t timeouts = 0;             // acquire() calls that timed out
  std::uint64_t buffer_error_flags = 0;   // buffers dequeued with V4L2_BUF_FLAG_ERROR (dropped)
  std::uint64_t clock_not_monotonic = 0;  // buffers without TIMESTAMP_MONOTONIC (dropped)
  std::uint64_t short_frames = 0;         // bytesused below the frame size (dropped)
  std::uint64_t timestamps_not_increasing = 0;  // frames stamped at or before their predecessor
  std::uint64_t bad_releases = 0;         // release() of a buffer not held
  std::uint64_t stream_errors = 0;        // DQBUF/QBUF/poll failures that broke the stream
  std::uint64_t device_lost = 0;          // streams given up for a reopen
  std::uint64_t reopen_attempts = 0;
  std::uint64_t reopen_failures = 0;
  std::uint64_t requeued_late = 0;        // buffers queued again only after a reopen (held across it)
};

// One control's outcome at start(), for the log and the tests.
struct V4l2ControlReport {
  const char* name = "";       // "exposure_auto", "exposure_absolute", "autogain", "gain", "trigger"
  std::uint32_t id = 0;        // V4L2_CID_*
  bool present = false;        // the device has it (VIDIOC_QUERYCTRL)
  bool requested = false;      // the configuration asks to set it
  bool applied = false;        // set, and read back
  std::int32_t minimum = 0, maximum = 0, step = 0, default_value = 0;
  std::int32_t value = 0;      // read back after start (when present)
  std::string note;            // why not applied, e.g. "absent: skipped", "EINVAL"
};

class V4l2Camera final : public hal::Camera {
 public:
  // Validates config (std::invalid_argument naming the field) and allocates the bookkeeping; the
  // device is opened by start().
  explicit V4l2Camera(V4l2CameraConfig config,
                      V4l2DeviceOps& ops = LinuxV4l2DeviceOps::instance());
  ~V4l2Camera() override;
  V4l2Camera(const V4l2Camera&) = delete;
  V4l2Camera& operator=(const V4l2Camera&) = delete;

  // ok; no_device (absent), unsupported (not a streaming capture device, or it will not give the
  // asked format/size/rate/timestamps), io_error (any other failure). last_error() says why.
  [[nodiscard]] hal::IoStatus start() override;
  void stop() override;
  [[nodiscard]] hal::IoStatus acquire(hal::Frame& out, std::int64_t timeout_ns) override;
  void release(std::uint32_t buffer_index) override;
  [[nodiscard]] hal::CameraStats stats() const override;
  [[nodiscard]] V4l2CameraStats detailed_stats() const;

  // V4L2_CID_EXPOSURE_ABSOLUTE (switching V4L2_CID_EXPOSURE_AUTO to manual first when present);
  // the value read back becomes the frames' exposure. bad_data outside the control's range.
  [[nodiscard]] hal::IoStatus set_exposure_us(std::int32_t exposure_us) override;
  // round(gain * unity) into the gain control (V4L2_CID_AUTOGAIN off first when present).
  [[nodiscard]] hal::IoStatus set_gain(float gain) override;
  // Reads the exposure control again (under auto exposure); unsupported without one.
  [[nodiscard]] hal::IoStatus refresh_exposure();

  // The last failure of start() or of a reopen, e.g. "/dev/video0 (vivid): device gave YUYV
  // 320x240, asked GREY 640x480". Call from the control thread.
  [[nodiscard]] std::string last_error() const;
  [[nodiscard]] const std::vector<V4l2ControlReport>& controls() const noexcept { return controls_; }
  // After start(): the path opened, the driver and card names (VIDIOC_QUERYCAP), what was
  // negotiated.
  [[nodiscard]] const std::string& device_path() const noexcept { return path_; }
  [[nodiscard]] std::string driver_name() const;
  [[nodiscard]] std::string card_name() const;
  [[nodiscard]] DeviceFormat device_format() const noexcept { return format_; }
  [[nodiscard]] double frame_rate_fps() const noexcept { return fps_; }
  [[nodiscard]] std::uint32_t buffer_count() const noexcept { return n_buffers_; }
  [[nodiscard]] TimestampSource timestamp_source() const noexcept { return ts_source_; }
  [[nodiscard]] std::int32_t exposure_us() const noexcept { return exposure_us_.load(std::memory_order_relaxed); }
  [[nodiscard]] const V4l2CameraConfig& config() const noexcept { return config_; }

  static constexpr std::uint32_t kMaxBuffers = 32;  // VIDEO_MAX_FRAME

 private:
  enum class SlotState : std::uint8_t { driver, held, released };
  enum class Link : std::uint8_t { closed, streaming, down, given_up };
  struct Slot {
    void* map = nullptr;          // this stream's mapping of V4L2 buffer i
    std::size_t map_len = 0;
    void* stale = nullptr;        // an earlier stream's mapping, held by the consumer
    std::size_t stale_len = 0;
    bool queued = false;          // in the kernel queue (capture/control thread only)
    std::atomic<SlotState> state{SlotState::driver};
  };
  using Counter = std::atomic<std::uint64_t>;
  static void bump(Counter& c) noexcept { c.fetch_add(1, std::memory_order_relaxed); }

  // Opens, configures, maps and starts streaming; on failure cleans up, fills error_ and returns the
  // status. first: from start() (controls reported in controls_), else a reopen (no allocation).
  hal::IoStatus open_stream(bool first) noexcept;
  hal::IoStatus configure_format() noexcept;
  hal::IoStatus apply_controls(bool report) noexcept;
  hal::IoStatus map_and_queue() noexcept;
  void close_stream() noexcept;           // STREAMOFF, unmap (held mappings kept as stale), close
  void lose_device(int err) noexcept;     // stream broken: close_stream + schedule the reopen
  bool try_reopen(std::int64_t now_ns) noexcept;
  int queue_buffer(std::uint32_t i) noexcept;  // VIDIOC_QBUF: 0 or -errno
  void recycle_released() noexcept;       // unmaps stale mappings and queues released buffers
  bool deliver(const v4l2_buffer& b, hal::Frame& out) noexcept;  // false: frame dropped, requeued
  void fail(const char* step, int err) noexcept;  // error_ = "<path> (<card>): <step> failed (<ERRNO>)"
  void failf(const char* fmt, ...) noexcept __attribute__((format(printf, 2, 3)));
  int find_control(std::uint32_t id, std::int32_t& min, std::int32_t& max, std::int32_t& step,
                   std::int32_t& def) noexcept;
  int set_control(std::uint32_t id, std::int32_t value) noexcept;
  int get_control(std::uint32_t id, std::int32_t& value) noexcept;
  void read_exposure() noexcept;
  [[nodiscard]] ExposureTiming timing() const noexcept;

  V4l2CameraConfig config_;
  V4l2DeviceOps& ops_;
  std::string path_;
  int fd_ = -1;
  int wake_fd_ = -1;
  std::atomic<Link> link_{Link::closed};
  hal::IoStatus down_status_ = hal::IoStatus::no_device;  // what acquire() says while down
  std::atomic<bool> started_{false};
  ReopenBackoff backoff_;
  SequenceTracker seq_;
  std::array<Slot, kMaxBuffers> slots_{};
  std::uint32_t n_buffers_ = 0;
  std::vector<std::unique_ptr<std::uint8_t[]>> grey_;  // conversion targets, one per slot
  std::size_t grey_size_ = 0;
  DeviceFormat format_{};
  hal::PixelFormat out_format_ = hal::PixelFormat::grey8;
  bool convert_ = false;
  double fps_ = 0.0;
  TimestampSource ts_source_ = TimestampSource::end_of_frame;
  std::int64_t last_t_ns_ = 0;
  bool have_last_t_ = false;
  std::array<char, 32> driver_{};
  std::array<char, 32> card_{};
  std::array<char, 320> error_{};
  std::vector<V4l2ControlReport> controls_;
  std::uint32_t gain_cid_ = 0;            // V4L2_CID_GAIN or _ANALOGUE_GAIN, 0 if none
  std::int32_t gain_unity_ = 1;
  bool has_exposure_ = false, has_exposure_auto_ = false, has_autogain_ = false;
  std::atomic<std::int32_t> exposure_us_{0};
  std::atomic<float> gain_{1.0F};

  Counter frames_{0}, dropped_{0}, reopens_{0}, conversions_{0}, timeouts_{0},
      buffer_error_flags_{0}, clock_not_monotonic_{0}, short_frames_{0},
      timestamps_not_increasing_{0}, bad_releases_{0}, stream_errors_{0}, device_lost_{0},
      reopen_attempts_{0}, reopen_failures_{0}, requeued_late_{0};
};

}  // namespace vio::drivers
