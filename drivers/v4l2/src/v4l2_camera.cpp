#include "vio/drivers/v4l2/v4l2_camera.hpp"

#include <linux/videodev2.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <utility>

#include "vio/drivers/v4l2/device_path.hpp"
#include "vio/drivers/v4l2/grey_conversion.hpp"
#include "vio/drivers/v4l2/v4l2_error.hpp"

namespace vio::drivers {
namespace {

constexpr std::uint32_t kCapture = V4L2_BUF_TYPE_VIDEO_CAPTURE;
constexpr std::int32_t kExposureUnitUs = 100;  // V4L2_CID_EXPOSURE_ABSOLUTE counts 100 us units

void validate(const V4l2CameraConfig& c) {
  auto bad = [](const std::string& what) { throw std::invalid_argument("V4l2CameraConfig: " + what); };
  if (c.width == 0 || c.height == 0 || c.width > 16384 || c.height > 16384) {
    bad("width and height must be 1..16384, got " + std::to_string(c.width) + "x" + std::to_string(c.height));
  }
  if (c.format == hal::PixelFormat::yuyv && c.width % 2 != 0) {
    bad("width " + std::to_string(c.width) + " must be even for YUYV (one U/V pair per two pixels)");
  }
  if (c.buffer_count < 2 || c.buffer_count > V4l2Camera::kMaxBuffers) {
    bad("buffer_count must be 2..32 (VIDEO_MAX_FRAME), got " + std::to_string(c.buffer_count));
  }
  if (!std::isfinite(c.fps) || c.fps < 0.0 || c.fps > 10000.0) {
    bad("fps must be 0 (leave the device's rate) or a rate up to 10000, got " + std::to_string(c.fps));
  }
  if (!std::isfinite(c.fps_tolerance) || c.fps_tolerance < 0.0 || c.fps_tolerance >= 1.0) {
    bad("fps_tolerance must be in [0, 1), got " + std::to_string(c.fps_tolerance));
  }
  if (c.exposure_us < 0 || c.nominal_exposure_us < 0) {
    bad("exposure_us and nominal_exposure_us must be >= 0");
  }
  if (!std::isfinite(c.gain) || c.gain < 0.0F || c.gain_raw_unity < 0) {
    bad("gain and gain_raw_unity must be >= 0");
  }
  if (c.readout_ns < 0) {
    bad("readout_ns must be >= 0, got " + std::to_string(c.readout_ns));
  }
  if (c.reopen_backoff_min_ns <= 0 || c.reopen_backoff_max_ns < c.reopen_backoff_min_ns) {
    bad("reopen_backoff_min_ns must be > 0 and reopen_backoff_max_ns >= reopen_backoff_min_ns");
  }
}

template <class T>
void clear(T& t) noexcept {
  std::memset(&t, 0, sizeof t);
}

std::string str(const char* s) { return std::string(s); }

}  // namespace

V4l2Camera::V4l2Camera(V4l2CameraConfig config, V4l2DeviceOps& ops)
    : config_(std::move(config)),
      ops_(ops),
      backoff_(config_.reopen_backoff_min_ns, config_.reopen_backoff_max_ns, config_.max_reopen_attempts) {
  validate(config_);
  path_ = resolve_v4l2_device_path(config_.device);
  convert_ = config_.convert_to_grey8 && needs_grey_conversion(config_.format);
  out_format_ = convert_ ? hal::PixelFormat::grey8 : config_.format;
  if (convert_) {
    grey_size_ = std::size_t{config_.width} * config_.height;
    grey_.resize(config_.buffer_count);
    for (auto& g : grey_) {
      g = std::make_unique<std::uint8_t[]>(grey_size_);
    }
  }
  exposure_us_.store(config_.nominal_exposure_us, std::memory_order_relaxed);
  controls_.reserve(5);
}

V4l2Camera::~V4l2Camera() {
  stop();
  for (Slot& s : slots_) {
    ops_.unmap(s.stale, s.stale_len);
    ops_.unmap(s.map, s.map_len);
    s.stale = s.map = nullptr;
  }
  if (wake_fd_ >= 0) {
    ops_.close(wake_fd_);
  }
}

void V4l2Camera::fail(const char* step, int err) noexcept {
  std::snprintf(error_.data(), error_.size(), "%s%s%s%s: %s failed (%s)", path_.c_str(),
                card_[0] != '\0' ? " (" : "", card_.data(), card_[0] != '\0' ? ")" : "", step, errno_name(err));
}

void V4l2Camera::failf(const char* fmt, ...) noexcept {
  int n = std::snprintf(error_.data(), error_.size(), "%s%s%s%s: ", path_.c_str(), card_[0] != '\0' ? " (" : "",
                        card_.data(), card_[0] != '\0' ? ")" : "");
  n = std::clamp(n, 0, static_cast<int>(error_.size()) - 1);
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(error_.data() + n, error_.size() - static_cast<std::size_t>(n), fmt, ap);
  va_end(ap);
}

std::string V4l2Camera::last_error() const { return str(error_.data()); }
std::string V4l2Camera::driver_name() const { return str(driver_.data()); }
std::string V4l2Camera::card_name() const { return str(card_.data()); }

hal::IoStatus V4l2Camera::start() {
  if (started_.load(std::memory_order_acquire)) {
    return hal::IoStatus::ok;
  }
  if (wake_fd_ < 0) {
    const int w = ops_.wake_open();
    if (w < 0) {
      fail("eventfd", -w);
      return hal::IoStatus::io_error;
    }
    wake_fd_ = w;
  }
  controls_.clear();
  backoff_.reset();
  const hal::IoStatus s = open_stream(true);
  if (s == hal::IoStatus::ok) {
    started_.store(true, std::memory_order_release);
  }
  return s;
}

void V4l2Camera::stop() {
  if (!started_.exchange(false, std::memory_order_acq_rel)) {
    return;
  }
  recycle_released();
  close_stream();
  link_.store(Link::closed, std::memory_order_release);
}

hal::IoStatus V4l2Camera::open_stream(bool first) noexcept {
  if (first) {
    error_[0] = '\0';  // a reopen keeps the failure that made it necessary until the next one
  }
  card_[0] = '\0';
  recycle_released();
  const int fd = ops_.open(path_.c_str());
  if (fd < 0) {
    if (-fd == ENOENT) {
      failf("no such device (open: ENOENT)%s", path_.find("/by-id/") != std::string::npos
                                                     ? "; is the camera plugged in? ls /dev/v4l/by-id"
                                                     : "");
    } else {
      fail("open", -fd);
    }
    return status_of_setup_errno(-fd);
  }
  fd_ = fd;
  v4l2_capability cap;
  clear(cap);
  if (const int rc = ops_.ioctl(fd_, VIDIOC_QUERYCAP, &cap); rc < 0) {
    fail(-rc == ENOTTY ? "VIDIOC_QUERYCAP (not a V4L2 device)" : "VIDIOC_QUERYCAP", -rc);
    close_stream();
    return -rc == ENOTTY ? hal::IoStatus::unsupported : status_of_setup_errno(-rc);
  }
  std::snprintf(driver_.data(), driver_.size(), "%.31s", reinterpret_cast<const char*>(cap.driver));
  std::snprintf(card_.data(), card_.size(), "%.31s", reinterpret_cast<const char*>(cap.card));
  const std::uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) != 0 ? cap.device_caps : cap.capabilities;
  if ((caps & V4L2_CAP_VIDEO_CAPTURE) == 0) {
    failf("not a single-planar video capture device (device_caps 0x%08x%s)", caps,
          (caps & V4L2_CAP_VIDEO_CAPTURE_MPLANE) != 0 ? ": multi-planar capture is not supported" : "");
    close_stream();
    return hal::IoStatus::unsupported;
  }
  if ((caps & V4L2_CAP_STREAMING) == 0) {
    failf("no streaming I/O (V4L2_CAP_STREAMING missing from device_caps 0x%08x)", caps);
    close_stream();
    return hal::IoStatus::unsupported;
  }
  hal::IoStatus s = configure_format();
  if (s == hal::IoStatus::ok) {
    s = apply_controls(first);
  }
  if (s == hal::IoStatus::ok) {
    s = map_and_queue();
  }
  if (s != hal::IoStatus::ok) {
    close_stream();
    return s;
  }
  seq_.restart();
  link_.store(Link::streaming, std::memory_order_release);
  return hal::IoStatus::ok;
}

hal::IoStatus V4l2Camera::configure_format() noexcept {
  v4l2_format f;
  clear(f);
  f.type = kCapture;
  f.fmt.pix.width = config_.width;
  f.fmt.pix.height = config_.height;
  f.fmt.pix.pixelformat = v4l2_fourcc_of(config_.format);
  f.fmt.pix.field = V4L2_FIELD_NONE;
  if (const int rc = ops_.ioctl(fd_, VIDIOC_S_FMT, &f); rc < 0) {
    fail(-rc == EBUSY ? "VIDIOC_S_FMT (in use by another process?)" : "VIDIOC_S_FMT", -rc);
    return -rc == EINVAL ? hal::IoStatus::unsupported : status_of_setup_errno(-rc);
  }
  clear(f);
  f.type = kCapture;
  if (const int rc = ops_.ioctl(fd_, VIDIOC_G_FMT, &f); rc < 0) {
    fail("VIDIOC_G_FMT", -rc);
    return status_of_setup_errno(-rc);
  }
  const DeviceFormat got{f.fmt.pix.width,        f.fmt.pix.height,      f.fmt.pix.pixelformat,
                         f.fmt.pix.field,        f.fmt.pix.bytesperline, f.fmt.pix.sizeimage};
  std::array<char, 200> msg{};
  if (!check_device_format({config_.width, config_.height, config_.format}, got, msg.data(), msg.size())) {
    failf("%s", msg.data());
    return hal::IoStatus::unsupported;
  }
  format_ = got;

  v4l2_streamparm p;
  clear(p);
  p.type = kCapture;
  const int grc = ops_.ioctl(fd_, VIDIOC_G_PARM, &p);
  if (config_.fps > 0.0) {
    if (grc < 0) {
      fail("VIDIOC_G_PARM (frame rate)", -grc);
      return -grc == ENOTTY || -grc == EINVAL ? hal::IoStatus::unsupported : status_of_setup_errno(-grc);
    }
    const double before = fps_of_interval(p.parm.capture.timeperframe.numerator,
                                          p.parm.capture.timeperframe.denominator);
    if ((p.parm.capture.capability & V4L2_CAP_TIMEPERFRAME) != 0) {
      const FrameInterval iv = interval_for_fps(config_.fps);
      clear(p);
      p.type = kCapture;
      p.parm.capture.timeperframe.numerator = iv.numerator;
      p.parm.capture.timeperframe.denominator = iv.denominator;
      if (const int rc = ops_.ioctl(fd_, VIDIOC_S_PARM, &p); rc < 0) {
        fail("VIDIOC_S_PARM (frame rate)", -rc);
        return status_of_setup_errno(-rc);
      }
      fps_ = fps_of_interval(p.parm.capture.timeperframe.numerator, p.parm.capture.timeperframe.denominator);
    } else {
      fps_ = before;  // the rate is fixed by the device (or by its input's timings)
    }
    if (!frame_rate_matches(config_.fps, fps_, config_.fps_tolerance)) {
      failf("device gave %.3f fps (%u/%u s per frame), asked %.3f fps%s", fps_,
            p.parm.capture.timeperframe.numerator, p.parm.capture.timeperframe.denominator, config_.fps,
            (p.parm.capture.capability & V4L2_CAP_TIMEPERFRAME) != 0
                ? ""
                : " (no V4L2_CAP_TIMEPERFRAME: the rate is not settable)");
      return hal::IoStatus::unsupported;
    }
  } else {
    fps_ = grc == 0 ? fps_of_interval(p.parm.capture.timeperframe.numerator, p.parm.capture.timeperframe.denominator)
                    : 0.0;
  }
  return hal::IoStatus::ok;
}

int V4l2Camera::find_control(std::uint32_t id, std::int32_t& min, std::int32_t& max, std::int32_t& step,
                             std::int32_t& def) noexcept {
  v4l2_queryctrl q;
  clear(q);
  q.id = id;
  if (const int rc = ops_.ioctl(fd_, VIDIOC_QUERYCTRL, &q); rc < 0) {
    return rc;
  }
  if ((q.flags & V4L2_CTRL_FLAG_DISABLED) != 0) {
    return -EINVAL;
  }
  min = q.minimum;
  max = q.maximum;
  step = q.step;
  def = q.default_value;
  return 0;
}

int V4l2Camera::set_control(std::uint32_t id, std::int32_t value) noexcept {
  v4l2_control c{id, value};
  return ops_.ioctl(fd_, VIDIOC_S_CTRL, &c);
}

int V4l2Camera::get_control(std::uint32_t id, std::int32_t& value) noexcept {
  v4l2_control c{id, 0};
  const int rc = ops_.ioctl(fd_, VIDIOC_G_CTRL, &c);
  if (rc == 0) {
    value = c.value;
  }
  return rc;
}

void V4l2Camera::read_exposure() noexcept {
  std::int32_t v = 0;
  if (has_exposure_ && get_control(V4L2_CID_EXPOSURE_ABSOLUTE, v) == 0) {
    exposure_us_.store(v * kExposureUnitUs, std::memory_order_relaxed);
  }
}

// One control at start: looked up, set when asked (value in range), read back. report: from
// start() (fills controls_, allocates); a reopen passes false and allocates nothing.
hal::IoStatus V4l2Camera::apply_controls(bool report) noexcept {
  struct Want {
    const char* name;
    std::uint32_t id;
    bool requested;
    std::int32_t value;
  };
  const bool manual = config_.auto_exposure == ControlMode::off || config_.exposure_us > 0;
  const bool gain_manual = config_.auto_gain == ControlMode::off || config_.gain > 0.0F;

  std::int32_t mn = 0, mx = 0, st = 0, df = 0;
  gain_cid_ = 0;
  if (find_control(V4L2_CID_GAIN, mn, mx, st, df) == 0) {
    gain_cid_ = V4L2_CID_GAIN;
  } else if (find_control(V4L2_CID_ANALOGUE_GAIN, mn, mx, st, df) == 0) {
    gain_cid_ = V4L2_CID_ANALOGUE_GAIN;
  }
  gain_unity_ = config_.gain_raw_unity > 0 ? config_.gain_raw_unity : std::max(mn, 1);
  if (gain_cid_ == 0) {
    gain_unity_ = 1;
  }
  const std::int32_t gain_raw =
      static_cast<std::int32_t>(std::lround(static_cast<double>(config_.gain) * gain_unity_));
  const std::array<Want, 5> wants{{
      {"exposure_auto", V4L2_CID_EXPOSURE_AUTO, manual || config_.auto_exposure == ControlMode::on,
       manual ? V4L2_EXPOSURE_MANUAL : V4L2_EXPOSURE_AUTO},
      {"exposure_absolute", V4L2_CID_EXPOSURE_ABSOLUTE, config_.exposure_us > 0,
       (config_.exposure_us + kExposureUnitUs / 2) / kExposureUnitUs},
      {"autogain", V4L2_CID_AUTOGAIN, gain_manual || config_.auto_gain == ControlMode::on, gain_manual ? 0 : 1},
      {"gain", gain_cid_ != 0 ? gain_cid_ : V4L2_CID_GAIN, config_.gain > 0.0F, gain_raw},
      {"trigger", config_.trigger_control_id, config_.external_trigger && config_.trigger_control_id != 0,
       config_.trigger_control_value},
  }};
  for (const Want& w : wants) {
    if (w.id == 0) {
      continue;  // no trigger control configured
    }
    V4l2ControlReport r;
    r.name = w.name;
    r.id = w.id;
    r.requested = w.requested;
    const int q = find_control(w.id, r.minimum, r.maximum, r.step, r.default_value);
    r.present = q == 0;
    const char* note = nullptr;
    int err = 0;
    if (!r.present) {
      note = w.requested ? "absent: skipped" : "absent";
    } else if (w.requested) {
      std::int32_t v = w.value;
      if (v < r.minimum || v > r.maximum) {
        note = "asked value outside the control's range: not set";
      } else {
        err = set_control(w.id, v);
        if (err == -EINVAL && w.id == V4L2_CID_EXPOSURE_AUTO && v == V4L2_EXPOSURE_AUTO) {
          v = V4L2_EXPOSURE_APERTURE_PRIORITY;  // UVC cameras offer only this automatic mode
          err = set_control(w.id, v);
        }
        r.applied = err == 0;
        if (err != 0) {
          note = errno_name(-err);
        }
      }
    }
    if (r.present) {
      (void)get_control(w.id, r.value);
    }
    if (w.id == V4L2_CID_EXPOSURE_ABSOLUTE) {
      has_exposure_ = r.present;
      if (r.present) {
        exposure_us_.store(r.value * kExposureUnitUs, std::memory_order_relaxed);
      } else {
        exposure_us_.store(config_.nominal_exposure_us, std::memory_order_relaxed);
      }
    } else if (w.id == V4L2_CID_EXPOSURE_AUTO) {
      has_exposure_auto_ = r.present;
    } else if (w.id == V4L2_CID_AUTOGAIN) {
      has_autogain_ = r.present;
    } else if (w.id == gain_cid_ && gain_cid_ != 0) {
      gain_.store(static_cast<float>(r.value) / static_cast<float>(gain_unity_), std::memory_order_relaxed);
    }
    const bool trigger = config_.external_trigger && w.id == config_.trigger_control_id;
    if (trigger && !r.applied) {
      // Without the trigger mode the sensor free-runs: pairing frames with trigger edges would
      // give wrong timestamps, so this is a failure, not a skip.
      failf("external trigger control 0x%08x could not be set to %d (%s)", w.id, w.value,
            r.present ? (note != nullptr ? note : "?") : "the device has no such control");
      if (report) {
        r.note = note != nullptr ? note : "";
        controls_.push_back(std::move(r));
      }
      return hal::IoStatus::unsupported;
    }
    if (report) {
      r.note = note != nullptr ? note : (r.applied ? "set" : "left as is");
      controls_.push_back(std::move(r));
    }
  }
  return hal::IoStatus::ok;
}

hal::IoStatus V4l2Camera::map_and_queue() noexcept {
  v4l2_requestbuffers rb;
  clear(rb);
  rb.count = config_.buffer_count;
  rb.type = kCapture;
  rb.memory = V4L2_MEMORY_MMAP;
  if (const int rc = ops_.ioctl(fd_, VIDIOC_REQBUFS, &rb); rc < 0) {
    fail(-rc == EBUSY ? "VIDIOC_REQBUFS (buffers in use: another process, or frames of the previous stream "
                        "still held)"
                      : "VIDIOC_REQBUFS (mmap streaming)",
         -rc);
    return -rc == EINVAL ? hal::IoStatus::unsupported : status_of_setup_errno(-rc);
  }
  if (rb.count < 2) {
    failf("VIDIOC_REQBUFS gave %u buffers for %u asked; at least 2 are needed", rb.count, config_.buffer_count);
    return hal::IoStatus::unsupported;
  }
  n_buffers_ = std::min(rb.count, config_.buffer_count);
  const std::uint64_t frame_bytes = std::uint64_t{format_.bytesperline} * (format_.height - 1U) +
                                    std::uint64_t{format_.width} * hal::bytes_per_pixel(config_.format);
  for (std::uint32_t i = 0; i < n_buffers_; ++i) {
    v4l2_buffer b;
    clear(b);
    b.type = kCapture;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = i;
    if (const int rc = ops_.ioctl(fd_, VIDIOC_QUERYBUF, &b); rc < 0) {
      fail("VIDIOC_QUERYBUF", -rc);
      return status_of_setup_errno(-rc);
    }
    const BufferClock clock = buffer_clock(b.flags);
    if (!clock.monotonic) {
      failf("buffer timestamps are not CLOCK_MONOTONIC (v4l2_buffer.flags 0x%08x: %s)", b.flags,
            (b.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) == V4L2_BUF_FLAG_TIMESTAMP_COPY ? "copied from output"
                                                                                     : "unknown clock");
      return hal::IoStatus::unsupported;
    }
    ts_source_ = clock.source;
    if (b.length < frame_bytes) {
      failf("buffer %u is %u bytes, a frame needs %llu", i, b.length, static_cast<unsigned long long>(frame_bytes));
      return hal::IoStatus::unsupported;
    }
    int err = 0;
    void* p = ops_.map(fd_, b.length, b.m.offset, &err);
    if (p == nullptr) {
      fail("mmap", -err);
      return status_of_setup_errno(-err);
    }
    Slot& s = slots_[i];
    s.map = p;
    s.map_len = b.length;
    s.queued = false;
    // A buffer the consumer still holds from an earlier stream is queued once it is released.
    if (s.state.load(std::memory_order_acquire) == SlotState::driver && s.stale == nullptr) {
      if (const int rc = queue_buffer(i); rc < 0) {
        fail("VIDIOC_QBUF", -rc);
        return status_of_setup_errno(-rc);
      }
    }
  }
  int type = static_cast<int>(kCapture);
  if (const int rc = ops_.ioctl(fd_, VIDIOC_STREAMON, &type); rc < 0) {
    fail("VIDIOC_STREAMON", -rc);
    return status_of_setup_errno(-rc);
  }
  return hal::IoStatus::ok;
}

int V4l2Camera::queue_buffer(std::uint32_t i) noexcept {
  v4l2_buffer b;
  clear(b);
  b.type = kCapture;
  b.memory = V4L2_MEMORY_MMAP;
  b.index = i;
  const int rc = ops_.ioctl(fd_, VIDIOC_QBUF, &b);
  if (rc == 0) {
    slots_[i].queued = true;
  }
  return rc;
}

void V4l2Camera::close_stream() noexcept {
  if (fd_ >= 0) {
    int type = static_cast<int>(kCapture);
    (void)ops_.ioctl(fd_, VIDIOC_STREAMOFF, &type);  // fails on a vanished device: closing anyway
  }
  for (Slot& s : slots_) {
    const SlotState st = s.state.load(std::memory_order_acquire);
    if (st != SlotState::driver && s.stale == nullptr) {
      s.stale = s.map;  // the consumer reads it until release()
      s.stale_len = s.map_len;
    } else {
      ops_.unmap(s.map, s.map_len);
    }
    s.map = nullptr;
    s.map_len = 0;
    s.queued = false;
  }
  if (fd_ >= 0) {
    ops_.close(fd_);
    fd_ = -1;
  }
  n_buffers_ = 0;
}

void V4l2Camera::recycle_released() noexcept {
  for (std::uint32_t i = 0; i < kMaxBuffers; ++i) {
    Slot& s = slots_[i];
    if (s.state.load(std::memory_order_acquire) != SlotState::released) {
      continue;
    }
    const bool late = s.stale != nullptr;
    if (late) {
      ops_.unmap(s.stale, s.stale_len);
      s.stale = nullptr;
      s.stale_len = 0;
    }
    s.state.store(SlotState::driver, std::memory_order_release);
    if (link_.load(std::memory_order_acquire) == Link::streaming && s.map != nullptr && !s.queued) {
      if (const int rc = queue_buffer(i); rc < 0) {
        const V4l2ErrorClass c = classify_stream_errno(-rc);
        if (c.action == V4l2ErrorAction::reopen) {
          bump(stream_errors_);
          down_status_ = c.status;
          lose_device(-rc);
          return;
        }
      } else if (late) {
        bump(requeued_late_);
      }
    }
  }
}

void V4l2Camera::lose_device(int err) noexcept {
  bump(device_lost_);
  fail("streaming", err);
  close_stream();
  link_.store(Link::down, std::memory_order_release);
  backoff_.lost(ops_.monotonic_ns());
}

bool V4l2Camera::try_reopen(std::int64_t now_ns) noexcept {
  bump(reopen_attempts_);
  if (open_stream(false) == hal::IoStatus::ok) {
    bump(reopens_);
    backoff_.reset();
    return true;
  }
  bump(reopen_failures_);
  backoff_.failed(now_ns);
  if (backoff_.exhausted()) {
    link_.store(Link::given_up, std::memory_order_release);
  }
  return false;
}

ExposureTiming V4l2Camera::timing() const noexcept {
  ExposureTiming t;
  t.exposure_ns = std::int64_t{exposure_us_.load(std::memory_order_relaxed)} * 1000;
  t.readout_ns = config_.readout_ns;
  t.rolling_shutter = config_.rolling_shutter;
  return t;
}

bool V4l2Camera::deliver(const v4l2_buffer& b, hal::Frame& out) noexcept {
  const std::uint32_t i = b.index;
  if (i >= n_buffers_) {
    bump(stream_errors_);  // a driver bug; nothing to requeue
    return false;
  }
  Slot& s = slots_[i];
  s.queued = false;
  const std::uint32_t gap = seq_.next(b.sequence);
  if (gap != 0U) {
    dropped_.fetch_add(gap, std::memory_order_relaxed);
  }
  const BufferClock clock = buffer_clock(b.flags);
  const std::uint64_t frame_bytes = std::uint64_t{format_.bytesperline} * (format_.height - 1U) +
                                    std::uint64_t{format_.width} * hal::bytes_per_pixel(config_.format);
  Counter* bad = nullptr;
  if ((b.flags & V4L2_BUF_FLAG_ERROR) != 0) {
    bad = &buffer_error_flags_;
  } else if (!clock.monotonic) {
    bad = &clock_not_monotonic_;
  } else if (b.bytesused < frame_bytes) {
    bad = &short_frames_;
  }
  if (bad != nullptr) {
    bump(*bad);
    bump(dropped_);  // captured, numbered, but unusable: lost to the consumer
    if (const int rc = queue_buffer(i); rc < 0 && classify_stream_errno(-rc).action == V4l2ErrorAction::reopen) {
      bump(stream_errors_);
      down_status_ = classify_stream_errno(-rc).status;
      lose_device(-rc);
    }
    return false;
  }
  const std::int64_t t_buf = ns_from_timeval(b.timestamp.tv_sec, b.timestamp.tv_usec);
  const std::int64_t t_ns = mid_exposure_t_ns(t_buf, clock.source, timing());
  if (have_last_t_ && t_ns <= last_t_ns_) {
    bump(timestamps_not_increasing_);
  }
  last_t_ns_ = t_ns;
  have_last_t_ = true;

  hal::FrameInfo& info = out.info;
  info.t_ns = t_ns;
  info.seq = seq_.seq64();
  info.exposure_us = exposure_us_.load(std::memory_order_relaxed);
  info.gain = gain_.load(std::memory_order_relaxed);
  info.width = format_.width;
  info.height = format_.height;
  info.format = out_format_;
  out.buffer_index = i;
  if (convert_) {
    convert_to_grey8(config_.format, static_cast<const std::uint8_t*>(s.map), format_.bytesperline,
                     format_.width, format_.height, grey_[i].get(), format_.width);
    bump(conversions_);
    info.stride_bytes = format_.width;
    out.data = grey_[i].get();
    out.size_bytes = grey_size_;
  } else {
    info.stride_bytes = format_.bytesperline;
    out.data = static_cast<const std::uint8_t*>(s.map);
    out.size_bytes = b.bytesused;
  }
  s.state.store(SlotState::held, std::memory_order_release);
  bump(frames_);
  return true;
}

hal::IoStatus V4l2Camera::acquire(hal::Frame& out, std::int64_t timeout_ns) {
  if (!started_.load(std::memory_order_acquire)) {
    return hal::IoStatus::not_started;
  }
  const std::int64_t deadline_ns = ops_.monotonic_ns() + std::max<std::int64_t>(timeout_ns, 0);
  bool poll_error = false;
  for (;;) {
    const std::uint64_t lost_before = device_lost_.load(std::memory_order_relaxed);
    recycle_released();
    if (device_lost_.load(std::memory_order_relaxed) != lost_before) {
      return down_status_;  // QBUF of a released buffer found the device gone: say so, as DQBUF would
    }
    const Link link = link_.load(std::memory_order_acquire);
    if (link == Link::given_up) {
      return hal::IoStatus::no_device;
    }
    if (link != Link::streaming) {
      const std::int64_t now = ops_.monotonic_ns();
      if (backoff_.due(now) && try_reopen(now)) {
        poll_error = false;
        continue;
      }
      if (link_.load(std::memory_order_acquire) == Link::given_up) {
        return hal::IoStatus::no_device;
      }
      if (now >= deadline_ns) {
        return down_status_;
      }
      ops_.sleep_until_ns(std::min(deadline_ns, backoff_.next_attempt_ns()));
      continue;
    }
    v4l2_buffer b;
    clear(b);
    b.type = kCapture;
    b.memory = V4L2_MEMORY_MMAP;
    int rc = ops_.ioctl(fd_, VIDIOC_DQBUF, &b);
    if (rc == 0) {
      if (deliver(b, out)) {
        return hal::IoStatus::ok;
      }
      continue;
    }
    if (rc == -EAGAIN && poll_error) {
      rc = -EIO;  // poll said error but there is nothing to dequeue: the queue stopped
    }
    const V4l2ErrorClass c = classify_stream_errno(-rc);
    if (c.action == V4l2ErrorAction::retry) {
      continue;
    }
    if (c.action == V4l2ErrorAction::wait) {
      const std::int64_t now = ops_.monotonic_ns();
      if (now >= deadline_ns) {
        bump(timeouts_);
        return hal::IoStatus::timeout;
      }
      const int w = ops_.wait(fd_, wake_fd_, deadline_ns - now);
      if (w < 0) {
        rc = w;
      } else {
        if ((w & kV4l2Woken) != 0) {
          ops_.wake_drain(wake_fd_);
        }
        poll_error = (w & kV4l2Error) != 0 && (w & kV4l2Readable) == 0;
        continue;
      }
    }
    const V4l2ErrorClass broken = classify_stream_errno(-rc);
    bump(stream_errors_);
    down_status_ = broken.status == hal::IoStatus::timeout ? hal::IoStatus::io_error : broken.status;
    lose_device(-rc);
    return down_status_;
  }
}

void V4l2Camera::release(std::uint32_t buffer_index) {
  if (buffer_index >= kMaxBuffers) {
    bump(bad_releases_);
    return;
  }
  SlotState expected = SlotState::held;
  if (!slots_[buffer_index].state.compare_exchange_strong(expected, SlotState::released,
                                                          std::memory_order_acq_rel)) {
    bump(bad_releases_);
    return;
  }
  if (wake_fd_ >= 0) {
    ops_.wake_signal(wake_fd_);  // the capture thread queues it (and may be waiting for a buffer)
  }
}

V4l2CameraStats V4l2Camera::detailed_stats() const {
  auto ld = [](const Counter& c) { return c.load(std::memory_order_relaxed); };
  V4l2CameraStats s;
  s.conversions = ld(conversions_);
  s.timeouts = ld(timeouts_);
  s.buffer_error_flags = ld(buffer_error_flags_);
  s.clock_not_monotonic = ld(clock_not_monotonic_);
  s.short_frames = ld(short_frames_);
  s.timestamps_not_increasing = ld(timestamps_not_increasing_);
  s.bad_releases = ld(bad_releases_);
  s.stream_errors = ld(stream_errors_);
  s.device_lost = ld(device_lost_);
  s.reopen_attempts = ld(reopen_attempts_);
  s.reopen_failures = ld(reopen_failures_);
  s.requeued_late = ld(requeued_late_);
  s.hal.frames = ld(frames_);
  s.hal.dropped = ld(dropped_);
  s.hal.reopens = ld(reopens_);
  s.hal.errors = s.buffer_error_flags + s.clock_not_monotonic + s.short_frames + s.bad_releases + s.stream_errors;
  return s;
}

hal::CameraStats V4l2Camera::stats() const { return detailed_stats().hal; }

hal::IoStatus V4l2Camera::set_exposure_us(std::int32_t exposure_us) {
  if (link_.load(std::memory_order_acquire) != Link::streaming) {
    return hal::IoStatus::not_started;
  }
  if (!has_exposure_) {
    return hal::IoStatus::unsupported;
  }
  std::int32_t mn = 0, mx = 0, st = 0, df = 0;
  if (find_control(V4L2_CID_EXPOSURE_ABSOLUTE, mn, mx, st, df) < 0) {
    return hal::IoStatus::unsupported;
  }
  const std::int32_t raw = (exposure_us + kExposureUnitUs / 2) / kExposureUnitUs;
  if (exposure_us <= 0 || raw < mn || raw > mx) {
    return hal::IoStatus::bad_data;
  }
  if (has_exposure_auto_) {
    std::int32_t mode = 0;
    if (get_control(V4L2_CID_EXPOSURE_AUTO, mode) == 0 && mode != V4L2_EXPOSURE_MANUAL &&
        set_control(V4L2_CID_EXPOSURE_AUTO, V4L2_EXPOSURE_MANUAL) < 0) {
      return hal::IoStatus::io_error;
    }
  }
  if (const int rc = set_control(V4L2_CID_EXPOSURE_ABSOLUTE, raw); rc < 0) {
    return rc == -ERANGE || rc == -EINVAL ? hal::IoStatus::bad_data : hal::IoStatus::io_error;
  }
  read_exposure();
  return hal::IoStatus::ok;
}

hal::IoStatus V4l2Camera::set_gain(float gain) {
  if (link_.load(std::memory_order_acquire) != Link::streaming) {
    return hal::IoStatus::not_started;
  }
  if (gain_cid_ == 0) {
    return hal::IoStatus::unsupported;
  }
  std::int32_t mn = 0, mx = 0, st = 0, df = 0;
  if (find_control(gain_cid_, mn, mx, st, df) < 0) {
    return hal::IoStatus::unsupported;
  }
  const double raw_d = static_cast<double>(gain) * gain_unity_;
  if (!std::isfinite(raw_d) || raw_d < mn - 0.5 || raw_d > mx + 0.5) {
    return hal::IoStatus::bad_data;
  }
  const auto raw = static_cast<std::int32_t>(std::lround(raw_d));
  if (has_autogain_) {
    std::int32_t on = 0;
    if (get_control(V4L2_CID_AUTOGAIN, on) == 0 && on != 0 && set_control(V4L2_CID_AUTOGAIN, 0) < 0) {
      return hal::IoStatus::io_error;
    }
  }
  if (const int rc = set_control(gain_cid_, raw); rc < 0) {
    return rc == -ERANGE || rc == -EINVAL ? hal::IoStatus::bad_data : hal::IoStatus::io_error;
  }
  std::int32_t back = raw;
  (void)get_control(gain_cid_, back);
  gain_.store(static_cast<float>(back) / static_cast<float>(gain_unity_), std::memory_order_relaxed);
  return hal::IoStatus::ok;
}

hal::IoStatus V4l2Camera::refresh_exposure() {
  if (link_.load(std::memory_order_acquire) != Link::streaming) {
    return hal::IoStatus::not_started;
  }
  if (!has_exposure_) {
    return hal::IoStatus::unsupported;
  }
  read_exposure();
  return hal::IoStatus::ok;
}

}  // namespace vio::drivers
