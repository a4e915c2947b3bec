#pragma once
// FakeV4l2Device: a scripted V4L2 capture device for V4l2Camera host tests (this machine's kernel
// has no V4L2). It interprets the VIDIOC_* requests the camera makes the way videobuf2 does: a
// queue of buffers the application queued, a done list the device filled, a frame counter that
// also counts frames captured while no buffer was queued (dropped), mmap'able buffers, controls.
// Time is manual (mono_ns); with period_ns > 0 the device captures a frame every period as time
// advances (in wait() and sleep_until_ns()). Faults: unplug() (every ioctl ENODEV, open ENOENT),
// one-shot errors on DQBUF / QBUF / REQBUFS, wrong formats, non-monotonic timestamps.
// All memory is allocated at construction, so allocation tests measure the camera only.
#include <linux/videodev2.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <climits>
#include <cstring>
#include <utility>
#include <vector>

#include "vio/drivers/v4l2/v4l2_device_ops.hpp"

namespace vio::drivers::test {

class FakeV4l2Device final : public V4l2DeviceOps {
 public:
  static constexpr std::uint32_t max_buffers = 32;
  struct Control {
    std::uint32_t id = 0;
    std::int32_t min = 0, max = 0, step = 1, def = 0, value = 0;
  };
  struct Done {
    std::uint32_t index = 0, sequence = 0, flags = 0, bytesused = 0;
    std::int64_t t_ns = 0;
  };

  explicit FakeV4l2Device(std::size_t buffer_bytes = 64 * 48 * 2)
      : buffer_bytes_(buffer_bytes), mem_(max_buffers * buffer_bytes) {}

  // --- what the device is (tests set these)
  bool present = true;
  int open_error = 0;  // != 0: open() fails with it
  std::uint32_t device_caps = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING;
  const char* card = "Fake Cam";
  bool force_format = false;  // S_FMT gives `forced` instead of what was asked
  v4l2_pix_format forced{};
  std::uint32_t bytesperline_pad = 0;
  bool rate_settable = true;
  std::uint32_t fixed_num = 1, fixed_den = 30;  // the rate when not settable
  std::uint32_t reqbufs_max = 8;
  std::uint32_t timestamp_flags = V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | V4L2_BUF_FLAG_TSTAMP_SRC_EOF;
  bool busy_while_mapped = false;  // REQBUFS EBUSY while mappings of an earlier open live (vb2)
  std::array<Control, 8> controls{};
  std::size_t n_controls = 0;
  std::int64_t period_ns = 0;  // > 0: a frame every period from next_frame_ns
  std::int64_t next_frame_ns = 0;
  std::int64_t frame_latency_ns = 0;  // frame stamped at its capture time minus this (EOF stamp)

  // --- state the tests read
  std::int64_t mono_ns = 1'000'000'000;
  int opens = 0, open_failures = 0, closes = 0, wakes = 0, streamons = 0;
  std::array<std::int64_t, 64> open_times{};
  int current_fd = -1;
  bool streaming = false;
  std::uint32_t n_buffers = 0;
  std::uint32_t sequence = 0;  // next frame's number
  std::uint64_t captured = 0, dropped_no_buffer = 0;
  int live_maps = 0, maps = 0, unmaps = 0;
  v4l2_pix_format fmt{};
  std::uint32_t tpf_num = 1, tpf_den = 30;

  // --- one-shot faults
  int dqbuf_error = 0, qbuf_error = 0, reqbufs_error = 0, streamon_error = 0;
  std::uint32_t next_frame_flags = 0;  // OR'ed into the next captured frame's flags
  std::uint32_t next_bytesused_short = 0;  // > 0: the next frame's bytesused

  void add_control(std::uint32_t id, std::int32_t mn, std::int32_t mx, std::int32_t def) {
    controls[n_controls++] = Control{id, mn, mx, 1, def, def};
  }
  Control* control(std::uint32_t id) noexcept {
    for (std::size_t i = 0; i < n_controls; ++i) {
      if (controls[i].id == id) return &controls[i];
    }
    return nullptr;
  }
  // The value of control id, or INT32_MIN when the device has none.
  std::int32_t value(std::uint32_t id) noexcept {
    const Control* c = control(id);
    return c != nullptr ? c->value : INT32_MIN;
  }
  void set_value(std::uint32_t id, std::int32_t v) noexcept {
    if (Control* c = control(id); c != nullptr) c->value = v;
  }
  void unplug() noexcept {
    present = false;
    unplugged_fd_ = current_fd;
  }
  void replug() noexcept { present = true; }
  bool is_queued(std::uint32_t i) const noexcept {
    return std::find(queue_.begin(), queue_.begin() + static_cast<std::ptrdiff_t>(nq_), i) !=
           queue_.begin() + static_cast<std::ptrdiff_t>(nq_);
  }
  std::size_t queued_count() const noexcept { return nq_; }
  std::uint8_t* buffer(std::uint32_t i) noexcept { return mem_.data() + i * buffer_bytes_; }

  // The device captures one frame now: into the oldest queued buffer, filled with fill(index,
  // sequence) bytes, or dropped (numbered, nothing to put it in). Returns false when dropped.
  bool capture() noexcept {
    const std::uint32_t seq = sequence++;
    ++captured;
    if (!streaming || nq_ == 0) {
      ++dropped_no_buffer;
      return false;
    }
    const std::uint32_t i = queue_[0];
    std::copy(queue_.begin() + 1, queue_.begin() + static_cast<std::ptrdiff_t>(nq_), queue_.begin());
    --nq_;
    std::uint8_t* p = buffer(i);
    for (std::size_t k = 0; k < fmt.sizeimage && k < buffer_bytes_; ++k) {
      p[k] = static_cast<std::uint8_t>(k * 3U + seq);
    }
    Done d;
    d.index = i;
    d.sequence = seq;
    d.flags = timestamp_flags | next_frame_flags;
    d.bytesused = next_bytesused_short != 0 ? next_bytesused_short : fmt.sizeimage;
    d.t_ns = mono_ns - frame_latency_ns;
    next_frame_flags = 0;
    next_bytesused_short = 0;
    done_[nd_++] = d;
    return true;
  }
  void advance_to(std::int64_t t_ns) noexcept {
    while (period_ns > 0 && next_frame_ns <= t_ns) {
      mono_ns = std::max(mono_ns, next_frame_ns);
      capture();
      next_frame_ns += period_ns;
    }
    mono_ns = std::max(mono_ns, t_ns);
  }

  // --- V4l2DeviceOps
  int open(const char*) noexcept override {
    open_times[static_cast<std::size_t>(opens) % open_times.size()] = mono_ns;
    ++opens;
    if (!present) {
      ++open_failures;
      return -ENOENT;
    }
    if (open_error != 0) {
      ++open_failures;
      return -open_error;
    }
    current_fd = 100 + opens;
    return current_fd;
  }
  void close(int fd) noexcept override {
    ++closes;
    if (fd == current_fd) {
      streaming = false;
      nq_ = nd_ = 0;
      owner_gen_ = 0;
      current_fd = -1;
    }
  }
  int ioctl(int fd, unsigned long request, void* arg) noexcept override {
    if (fd == unplugged_fd_ || (!present && fd == current_fd)) {
      return -ENODEV;
    }
    if (fd != current_fd) {
      return -EBADF;
    }
    switch (request) {
      case VIDIOC_QUERYCAP: {
        auto* c = static_cast<v4l2_capability*>(arg);
        std::memset(c, 0, sizeof *c);
        std::strncpy(reinterpret_cast<char*>(c->driver), "fake", sizeof c->driver - 1);
        std::strncpy(reinterpret_cast<char*>(c->card), card, sizeof c->card - 1);
        c->device_caps = device_caps;
        c->capabilities = device_caps | V4L2_CAP_DEVICE_CAPS;
        return 0;
      }
      case VIDIOC_S_FMT: {
        auto* f = static_cast<v4l2_format*>(arg);
        if (force_format) {
          fmt = forced;
        } else {
          fmt = f->fmt.pix;
          const std::uint32_t bpp = fmt.pixelformat == V4L2_PIX_FMT_GREY ? 1U : 2U;
          fmt.bytesperline = fmt.width * bpp + bytesperline_pad;
          fmt.sizeimage = fmt.bytesperline * fmt.height;
          fmt.field = V4L2_FIELD_NONE;
        }
        f->fmt.pix = fmt;
        return 0;
      }
      case VIDIOC_G_FMT:
        static_cast<v4l2_format*>(arg)->fmt.pix = fmt;
        return 0;
      case VIDIOC_G_PARM:
      case VIDIOC_S_PARM: {
        auto* p = static_cast<v4l2_streamparm*>(arg);
        if (request == VIDIOC_S_PARM && rate_settable) {
          tpf_num = p->parm.capture.timeperframe.numerator;
          tpf_den = p->parm.capture.timeperframe.denominator;
        } else if (!rate_settable) {
          tpf_num = fixed_num;
          tpf_den = fixed_den;
        }
        std::memset(&p->parm, 0, sizeof p->parm);
        p->parm.capture.capability = rate_settable ? V4L2_CAP_TIMEPERFRAME : 0U;
        p->parm.capture.timeperframe.numerator = tpf_num;
        p->parm.capture.timeperframe.denominator = tpf_den;
        return 0;
      }
      case VIDIOC_QUERYCTRL: {
        auto* q = static_cast<v4l2_queryctrl*>(arg);
        const Control* c = control(q->id);
        if (c == nullptr) return -EINVAL;
        q->minimum = c->min;
        q->maximum = c->max;
        q->step = c->step;
        q->default_value = c->def;
        q->flags = 0;
        return 0;
      }
      case VIDIOC_G_CTRL:
      case VIDIOC_S_CTRL: {
        auto* v = static_cast<v4l2_control*>(arg);
        Control* c = control(v->id);
        if (c == nullptr) return -EINVAL;
        if (request == VIDIOC_G_CTRL) {
          v->value = c->value;
          return 0;
        }
        if (v->value < c->min || v->value > c->max) return -ERANGE;
        c->value = v->value;
        return 0;
      }
      case VIDIOC_REQBUFS: {
        auto* r = static_cast<v4l2_requestbuffers*>(arg);
        if (reqbufs_error != 0) return -std::exchange(reqbufs_error, 0);
        if (busy_while_mapped && old_maps_live()) return -EBUSY;
        r->count = std::min(r->count, reqbufs_max);
        n_buffers = r->count;
        owner_gen_ = opens;
        return 0;
      }
      case VIDIOC_QUERYBUF: {
        auto* b = static_cast<v4l2_buffer*>(arg);
        if (b->index >= n_buffers) return -EINVAL;
        b->flags = timestamp_flags;
        b->length = static_cast<std::uint32_t>(buffer_bytes_);
        b->m.offset = static_cast<std::uint32_t>(b->index * buffer_bytes_);
        return 0;
      }
      case VIDIOC_QBUF: {
        auto* b = static_cast<v4l2_buffer*>(arg);
        if (qbuf_error != 0) return -std::exchange(qbuf_error, 0);
        if (b->index >= n_buffers || is_queued(b->index)) return -EINVAL;
        queue_[nq_++] = b->index;
        return 0;
      }
      case VIDIOC_DQBUF: {
        auto* b = static_cast<v4l2_buffer*>(arg);
        if (dqbuf_error != 0) return -std::exchange(dqbuf_error, 0);
        if (nd_ == 0) return -EAGAIN;
        const Done d = done_[0];
        std::copy(done_.begin() + 1, done_.begin() + static_cast<std::ptrdiff_t>(nd_), done_.begin());
        --nd_;
        b->index = d.index;
        b->sequence = d.sequence;
        b->flags = d.flags;
        b->bytesused = d.bytesused;
        b->timestamp.tv_sec = d.t_ns / 1'000'000'000;
        b->timestamp.tv_usec = (d.t_ns % 1'000'000'000) / 1'000;
        return 0;
      }
      case VIDIOC_STREAMON:
        if (streamon_error != 0) return -std::exchange(streamon_error, 0);
        streaming = true;
        ++streamons;
        return 0;
      case VIDIOC_STREAMOFF:
        streaming = false;
        nq_ = nd_ = 0;
        return 0;
      default:
        return -ENOTTY;
    }
  }
  void* map(int fd, std::size_t length, std::int64_t offset, int* error) noexcept override {
    if (fd != current_fd || length > buffer_bytes_ || offset < 0 ||
        static_cast<std::size_t>(offset) >= mem_.size()) {
      *error = -EINVAL;
      return nullptr;
    }
    ++maps;
    ++live_maps;
    void* p = mem_.data() + offset;
    for (auto& r : records_) {
      if (r.addr == nullptr) {
        r = {p, opens};
        break;
      }
    }
    return p;
  }
  void unmap(void* addr, std::size_t) noexcept override {
    if (addr == nullptr) return;
    ++unmaps;
    --live_maps;
    for (auto& r : records_) {
      if (r.addr == addr) {
        r = {};
        break;
      }
    }
  }
  bool mapped(const void* addr) const noexcept {
    return std::any_of(records_.begin(), records_.end(), [addr](const Record& r) { return r.addr == addr; });
  }
  int wake_open() noexcept override { return 99; }
  void wake_signal(int) noexcept override { ++wakes, ++wake_pending_; }
  void wake_drain(int) noexcept override { wake_pending_ = 0; }
  int wait(int fd, int, std::int64_t timeout_ns) noexcept override {
    const std::int64_t end = mono_ns + timeout_ns;
    for (;;) {
      int mask = 0;
      if (wake_pending_ > 0) mask |= kV4l2Woken;
      if (fd == unplugged_fd_ || (!present && fd == current_fd)) mask |= kV4l2Error;
      if (nd_ > 0) mask |= kV4l2Readable;
      if (mask != 0) return mask;
      if (period_ns <= 0 || next_frame_ns > end) {
        mono_ns = std::max(mono_ns, end);
        return 0;
      }
      advance_to(next_frame_ns);
    }
  }
  void sleep_until_ns(std::int64_t t_ns) noexcept override { advance_to(t_ns); }
  std::int64_t monotonic_ns() noexcept override { return mono_ns; }

 private:
  struct Record {
    void* addr = nullptr;
    int gen = 0;
  };
  bool old_maps_live() const noexcept {
    return std::any_of(records_.begin(), records_.end(),
                       [this](const Record& r) { return r.addr != nullptr && r.gen != opens; });
  }
  std::size_t buffer_bytes_;
  std::vector<std::uint8_t> mem_;
  std::array<std::uint32_t, max_buffers> queue_{};
  std::size_t nq_ = 0;
  std::array<Done, max_buffers> done_{};
  std::size_t nd_ = 0;
  std::array<Record, 2 * max_buffers> records_{};
  int unplugged_fd_ = -1;
  int owner_gen_ = 0;
  int wake_pending_ = 0;
};

}  // namespace vio::drivers::test
