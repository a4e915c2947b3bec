// V4l2Camera against the real kernel: the vivid test driver in a qemu guest (tests/hil/run-guest.sh
// --module 'vivid node_types=0x101 n_devs=1' --tool v4l2-ctl): /dev/video0 is vivid's capture
// node, /dev/video1 its output node. Covered: format/rate negotiation and the driver's refusals
// of what vivid cannot give, 100-frame streaming with monotonic stamps, sequence numbers, the
// buffer cycle (zero copy), drops (held buffers, vivid's percentage_of_dropped_buffers), a
// V4L2_BUF_FLAG_ERROR buffer, controls, v4l2-ctl interop, frames injected through vivid's output
// -> capture loopback with an embedded counter (GREY and YUYV), and a simulated unplug (vivid's
// disconnect control) recovered by the driver's reopen. Under TCG emulation the timings printed
// here show that calls return promptly, not real-time behaviour.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "vio/drivers/v4l2/v4l2_camera.hpp"
#include "vio/rt/alloc_guard.hpp"
#include "vio/rt/clock.hpp"

namespace vio::drivers {
namespace {

constexpr std::int64_t ms = 1'000'000;
constexpr const char* cap_dev = "/dev/video0";
constexpr const char* out_dev = "/dev/video1";
constexpr const char* v4l2_ctl = "/usr/bin/v4l2-ctl";

int sh(const std::string& cmd) {
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

std::string run(const std::string& cmd) {
  const std::string out = "/tmp/hil-cmd.txt";
  (void)sh(cmd + " > " + out + " 2>&1");
  std::ifstream in(out);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string ctl(const std::string& dev, const std::string& args) {
  return run(std::string(v4l2_ctl) + " -d " + dev + " " + args);
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

std::size_t count_of(const std::string& s, const std::string& part) {
  std::size_t n = 0;
  for (std::size_t p = s.find(part); p != std::string::npos; p = s.find(part, p + part.size())) ++n;
  return n;
}

V4l2CameraConfig camera_config(hal::PixelFormat f, std::uint32_t w, std::uint32_t h, double fps) {
  V4l2CameraConfig c;
  c.device = cap_dev;
  c.width = w;
  c.height = h;
  c.format = f;
  c.fps = fps;
  c.buffer_count = 4;
  c.reopen_backoff_min_ns = 20 * ms;
  c.reopen_backoff_max_ns = 200 * ms;
  return c;
}

void print_stats(const char* what, const V4l2Camera& cam) {
  const V4l2CameraStats s = cam.detailed_stats();
  std::printf("%s: frames %llu dropped %llu errors %llu conversions %llu timeouts %llu buffer_error_flags %llu "
              "reopens %llu (attempts %llu, failures %llu) requeued_late %llu\n",
              what, static_cast<unsigned long long>(s.hal.frames), static_cast<unsigned long long>(s.hal.dropped),
              static_cast<unsigned long long>(s.hal.errors), static_cast<unsigned long long>(s.conversions),
              static_cast<unsigned long long>(s.timeouts), static_cast<unsigned long long>(s.buffer_error_flags),
              static_cast<unsigned long long>(s.hal.reopens), static_cast<unsigned long long>(s.reopen_attempts),
              static_cast<unsigned long long>(s.reopen_failures), static_cast<unsigned long long>(s.requeued_late));
}

class V4l2Hil : public ::testing::Test {
 protected:
  void SetUp() override {
    if (geteuid() != 0 || access(cap_dev, F_OK) != 0 || access(v4l2_ctl, X_OK) != 0) {
      GTEST_SKIP() << "needs root, vivid's /dev/video0 and v4l2-ctl (run through tests/hil/run-guest.sh)";
    }
    // Webcam input, vivid's defaults for everything the cases change.
    (void)ctl(cap_dev, "-i 0");
    (void)ctl(cap_dev, "--set-ctrl percentage_of_dropped_buffers=0,timestamp_source=0,gain_automatic=1");
  }
};

TEST_F(V4l2Hil, RefusesWhatVividCannotGiveNamingWhatItGave) {
  {
    // vivid's webcam offers 640x480 at up to 25 fps (VIDIOC_ENUM_FRAMEINTERVALS): 30 is refused.
    V4l2Camera cam(camera_config(hal::PixelFormat::grey8, 640, 480, 30.0));
    EXPECT_EQ(cam.start(), hal::IoStatus::unsupported);
    std::printf("30 fps at 640x480: %s\n", cam.last_error().c_str());
    EXPECT_TRUE(contains(cam.last_error(), "/dev/video0 (vivid): device gave 25.000 fps")) << cam.last_error();
  }
  {
    // A size the webcam does not have: vivid picks one of its sizes instead.
    V4l2Camera cam(camera_config(hal::PixelFormat::grey8, 700, 500, 0.0));
    EXPECT_EQ(cam.start(), hal::IoStatus::unsupported);
    std::printf("700x500: %s\n", cam.last_error().c_str());
    EXPECT_TRUE(contains(cam.last_error(), "device gave GREY ")) << cam.last_error();
    EXPECT_TRUE(contains(cam.last_error(), ", asked GREY 700x500")) << cam.last_error();
  }
  {
    V4l2CameraConfig c = camera_config(hal::PixelFormat::grey8, 640, 480, 25.0);
    c.device = "/dev/video1";  // the output node
    V4l2Camera out(c);
    EXPECT_EQ(out.start(), hal::IoStatus::unsupported);
    std::printf("output node: %s\n", out.last_error().c_str());
    EXPECT_TRUE(contains(out.last_error(), "not a single-planar video capture device")) << out.last_error();
    c.device = "/dev/video9";
    V4l2Camera none(c);
    EXPECT_EQ(none.start(), hal::IoStatus::no_device);
    EXPECT_TRUE(contains(none.last_error(), "/dev/video9: no such device")) << none.last_error();
  }
}

// 100 frames of GREY 640x480 at 25 fps (the webcam's best rate at that size), opened by a
// /dev/v4l/by-id name (no udev in the guest: the link is made here as udev would).
TEST_F(V4l2Hil, Streams100GreyFramesZeroCopyWithMonotonicStamps) {
  ASSERT_EQ(sh("mkdir -p /dev/v4l/by-id && ln -sf ../../video0 /dev/v4l/by-id/platform-vivid-000-video-index0"), 0);
  V4l2CameraConfig c = camera_config(hal::PixelFormat::grey8, 640, 480, 25.0);
  c.device = "platform-vivid-000-video-index0";
  c.exposure_us = 5000;          // vivid has no exposure control: reported, skipped
  c.gain = 1.5F;                 // vivid's gain 0..255; its default 100 taken as unity here
  c.gain_raw_unity = 100;
  c.nominal_exposure_us = 5000;
  V4l2Camera cam(c);
  ASSERT_EQ(cam.start(), hal::IoStatus::ok) << cam.last_error();
  EXPECT_EQ(cam.device_path(), "/dev/v4l/by-id/platform-vivid-000-video-index0");
  EXPECT_EQ(cam.driver_name(), "vivid");
  EXPECT_NEAR(cam.frame_rate_fps(), 25.0, 1e-9);
  EXPECT_EQ(cam.buffer_count(), 4U);
  EXPECT_EQ(cam.timestamp_source(), TimestampSource::end_of_frame) << "vivid's default: ts-src-eof";
  for (const V4l2ControlReport& r : cam.controls()) {
    std::printf("control %-18s id 0x%08x present %d requested %d applied %d range [%d, %d] value %d: %s\n", r.name,
                r.id, r.present, r.requested, r.applied, r.minimum, r.maximum, r.value, r.note.c_str());
    if (std::string(r.name) == "gain") {
      EXPECT_TRUE(r.present && r.applied);
      EXPECT_EQ(r.value, 150);
    }
    if (std::string(r.name) == "exposure_absolute") {
      EXPECT_FALSE(r.present);
      EXPECT_EQ(r.note, "absent: skipped");
    }
    if (std::string(r.name) == "autogain") {
      EXPECT_TRUE(r.applied) << "manual gain turns vivid's gain_automatic off";
      EXPECT_EQ(r.value, 0);
    }
  }
  EXPECT_TRUE(contains(ctl(cap_dev, "--get-ctrl gain"), "gain: 150"));
  EXPECT_EQ(cam.set_exposure_us(2000), hal::IoStatus::unsupported);
  EXPECT_EQ(cam.set_gain(2.0F), hal::IoStatus::ok);
  EXPECT_TRUE(contains(ctl(cap_dev, "--get-ctrl gain"), "gain: 200"));
  EXPECT_EQ(cam.set_gain(3.0F), hal::IoStatus::bad_data) << "300 > 255";

  // Interop while we stream: v4l2-ctl reads back what we negotiated, and cannot take the queue.
  const std::string fmt = ctl(cap_dev, "--get-fmt-video");
  EXPECT_TRUE(contains(fmt, "Width/Height      : 640/480")) << fmt;
  EXPECT_TRUE(contains(fmt, "'GREY'")) << fmt;

  std::map<std::uint32_t, const std::uint8_t*> pointer_of;
  std::vector<std::uint32_t> indices;
  std::int64_t first_t = 0, last_t = 0;
  std::uint64_t first_seq = 0, last_seq = 0;
  int non_increasing = 0;
  std::int64_t max_ahead_ns = -2000 * ms;
  for (int k = 0; k < 100; ++k) {
    hal::Frame f;
    ASSERT_EQ(cam.acquire(f, 2000 * ms), hal::IoStatus::ok) << "frame " << k << ": " << cam.last_error();
    // vivid stamps end-of-frame buffers 9/10 of a frame period after the instant it fills them
    // (simulating the readout) and hands them over at once, so its EOF stamps run up to a frame
    // period ahead of the dequeue; a real sensor's are in the past.
    const std::int64_t now = rt::monotonic_now_ns();
    EXPECT_LE(f.info.t_ns, now + 40 * ms) << "CLOCK_MONOTONIC, within a frame period of now";
    EXPECT_GT(f.info.t_ns, now - 2000 * ms);
    max_ahead_ns = std::max(max_ahead_ns, f.info.t_ns - now);
    if (k == 0) {
      first_t = f.info.t_ns;
      first_seq = f.info.seq;
    } else {
      non_increasing += f.info.t_ns <= last_t || f.info.seq <= last_seq ? 1 : 0;
    }
    last_t = f.info.t_ns;
    last_seq = f.info.seq;
    EXPECT_EQ(f.info.width, 640U);
    EXPECT_EQ(f.info.stride_bytes, 640U);
    EXPECT_EQ(f.info.format, hal::PixelFormat::grey8);
    EXPECT_FLOAT_EQ(f.info.gain, 2.0F);
    EXPECT_EQ(f.size_bytes, 640U * 480U);
    auto [it, fresh] = pointer_of.emplace(f.buffer_index, f.data);
    EXPECT_EQ(it->second, f.data) << "buffer " << f.buffer_index << " always at its one mapping";
    indices.push_back(f.buffer_index);
    cam.release(f.buffer_index);
  }
  EXPECT_EQ(non_increasing, 0);
  EXPECT_EQ(pointer_of.size(), 4U) << "the four mmap'ed buffers, no copies";
  for (std::size_t k = 4; k < indices.size(); ++k) {
    EXPECT_EQ(indices[k], indices[k - 4]) << "buffers cycle in queue order (k = " << k << ")";
  }
  const V4l2CameraStats s = cam.detailed_stats();
  EXPECT_EQ(s.hal.frames, 100U);
  EXPECT_EQ(last_seq - first_seq, 99U + s.hal.dropped) << "every sequence step is a frame or a counted drop";
  EXPECT_EQ(s.hal.errors, 0U);
  EXPECT_EQ(s.conversions, 0U);
  const double mean_period_ms = rt::ms_from_ns(last_t - first_t) / static_cast<double>(last_seq - first_seq);
  std::printf("100 frames: seq %llu..%llu, %llu dropped, mean frame period %.2f ms (25 fps = 40 ms), "
              "stamps at most %.1f ms ahead of the dequeue\n",
              static_cast<unsigned long long>(first_seq), static_cast<unsigned long long>(last_seq),
              static_cast<unsigned long long>(s.hal.dropped), mean_period_ms, rt::ms_from_ns(max_ahead_ns));
  EXPECT_NEAR(mean_period_ms, 40.0, 4.0) << "vivid's frame clock, per sequence number";

  // The queue is ours while streaming; after stop() v4l2-ctl streams the same device.
  const std::string busy = ctl(cap_dev, "--stream-mmap --stream-count=1 --verbose");
  EXPECT_TRUE(contains(busy, "busy")) << busy;
  EXPECT_EQ(count_of(busy, "cap dqbuf:"), 0U) << busy;
  cam.stop();
  const std::string after = ctl(cap_dev, "--stream-mmap --stream-count=5 --verbose");
  EXPECT_EQ(count_of(after, "cap dqbuf:"), 5U) << after;
  EXPECT_TRUE(contains(after, "ts-monotonic")) << after;
  print_stats("grey 640x480", cam);
}

TEST_F(V4l2Hil, Yuyv30FpsAt640x360ConvertedToGrey) {
  V4l2Camera cam(camera_config(hal::PixelFormat::yuyv, 640, 360, 30.0));
  ASSERT_EQ(cam.start(), hal::IoStatus::ok) << cam.last_error();
  EXPECT_NEAR(cam.frame_rate_fps(), 30.0, 1e-9);
  EXPECT_TRUE(contains(ctl(cap_dev, "--get-fmt-video"), "'YUYV'"));
  std::set<const std::uint8_t*> pointers;
  for (int k = 0; k < 30; ++k) {
    hal::Frame f;
    ASSERT_EQ(cam.acquire(f, 2000 * ms), hal::IoStatus::ok) << cam.last_error();
    EXPECT_EQ(f.info.format, hal::PixelFormat::grey8);
    EXPECT_EQ(f.info.stride_bytes, 640U);
    pointers.insert(f.data);
    cam.release(f.buffer_index);
  }
  EXPECT_EQ(cam.detailed_stats().conversions, 30U);
  EXPECT_EQ(pointers.size(), 4U) << "one preallocated grey buffer per V4L2 buffer";
  print_stats("yuyv 640x360", cam);
}

TEST_F(V4l2Hil, CountsDropsFromHeldBuffersAndVividDroppedBuffers) {
  V4l2Camera cam(camera_config(hal::PixelFormat::grey8, 640, 480, 25.0));
  ASSERT_EQ(cam.start(), hal::IoStatus::ok) << cam.last_error();
  // Hold every buffer for 400 ms (about 10 frame periods): vivid has nowhere to put those frames.
  std::vector<hal::Frame> held(4);
  for (auto& f : held) {
    ASSERT_EQ(cam.acquire(f, 2000 * ms), hal::IoStatus::ok);
  }
  hal::Frame f;
  EXPECT_EQ(cam.acquire(f, 400 * ms), hal::IoStatus::timeout);
  for (auto& h : held) {
    cam.release(h.buffer_index);
  }
  ASSERT_EQ(cam.acquire(f, 2000 * ms), hal::IoStatus::ok);
  const std::uint64_t gap = f.info.seq - held.back().info.seq - 1U;
  cam.release(f.buffer_index);
  std::printf("held 4 buffers 400 ms: %llu frames dropped (seq %llu -> %llu)\n",
              static_cast<unsigned long long>(gap), static_cast<unsigned long long>(held.back().info.seq),
              static_cast<unsigned long long>(f.info.seq));
  EXPECT_GE(gap, 5U);
  EXPECT_EQ(cam.stats().dropped, gap);

  // vivid skips filling a random half of the frames but numbers them: gaps in the sequence.
  EXPECT_TRUE(contains(ctl(cap_dev, "--set-ctrl percentage_of_dropped_buffers=50 && echo set"), "set"));
  const std::uint64_t before = cam.stats().dropped;
  std::uint64_t first = 0, last = 0;
  for (int k = 0; k < 30; ++k) {
    ASSERT_EQ(cam.acquire(f, 2000 * ms), hal::IoStatus::ok);
    if (k == 0) first = f.info.seq;
    last = f.info.seq;
    cam.release(f.buffer_index);
  }
  (void)ctl(cap_dev, "--set-ctrl percentage_of_dropped_buffers=0");
  const std::uint64_t dropped = cam.stats().dropped - before;
  std::printf("percentage_of_dropped_buffers=50: 30 frames over seq %llu..%llu, %llu dropped\n",
              static_cast<unsigned long long>(first), static_cast<unsigned long long>(last),
              static_cast<unsigned long long>(dropped));
  EXPECT_GE(dropped, 10U);
  EXPECT_GE(dropped, last - first - 29U) << "every gap inside the window is counted";

  // One buffer flagged V4L2_BUF_FLAG_ERROR: dropped and counted, streaming goes on.
  EXPECT_TRUE(contains(ctl(cap_dev, "--set-ctrl inject_v4l2_buf_flag_error=1 && echo set"), "set"));
  for (int k = 0; k < 10; ++k) {
    ASSERT_EQ(cam.acquire(f, 2000 * ms), hal::IoStatus::ok);
    cam.release(f.buffer_index);
  }
  EXPECT_EQ(cam.detailed_stats().buffer_error_flags, 1U);
  print_stats("drops", cam);
}

TEST_F(V4l2Hil, StartOfExposureStampsFromVivid) {
  (void)ctl(cap_dev, "--set-ctrl timestamp_source=1");  // "Start of Exposure"
  V4l2CameraConfig c = camera_config(hal::PixelFormat::grey8, 640, 480, 25.0);
  c.nominal_exposure_us = 10'000;
  V4l2Camera cam(c);
  ASSERT_EQ(cam.start(), hal::IoStatus::ok) << cam.last_error();
  EXPECT_EQ(cam.timestamp_source(), TimestampSource::start_of_exposure);
  for (int k = 0; k < 10; ++k) {
    hal::Frame f;
    ASSERT_EQ(cam.acquire(f, 2000 * ms), hal::IoStatus::ok);
    const std::int64_t now = rt::monotonic_now_ns();
    EXPECT_EQ(f.info.exposure_us, 10'000);
    // SOE + E/2: vivid's start-of-exposure stamp is the fill instant, in the past of the dequeue.
    EXPECT_LE(f.info.t_ns, now + 5 * ms);
    EXPECT_GT(f.info.t_ns, now - 2000 * ms);
    cam.release(f.buffer_index);
  }
}

TEST_F(V4l2Hil, AcquireAndReleaseAllocateNothingOnTheRealDevice) {
  V4l2Camera cam(camera_config(hal::PixelFormat::yuyv, 640, 360, 30.0));
  ASSERT_EQ(cam.start(), hal::IoStatus::ok) << cam.last_error();
  rt::AllocGuard guard;
  int ok = 0;
  for (int k = 0; k < 20; ++k) {
    hal::Frame f;
    if (cam.acquire(f, 2000 * ms) == hal::IoStatus::ok) {
      ++ok;
      cam.release(f.buffer_index);
    }
  }
  hal::Frame f;
  (void)cam.acquire(f, 0);
  EXPECT_EQ(guard.allocations(), 0U);
  EXPECT_EQ(ok, 20);
}

// Frames injected through vivid's output with a frame counter in the first 8 bytes and a pattern
// derived from it everywhere else; vivid's capture samples the current output frame at its own
// rate (frames repeat or are skipped, hil-probe notes), so the check is: every captured frame is
// bit-exactly one injected frame, counters never go backwards, and skips are counted.
void loopback(hal::PixelFormat format) {
  const bool yuyv = format == hal::PixelFormat::yuyv;
  const char* fourcc = yuyv ? "YUYV" : "GREY";
  const std::uint32_t w = 640, h = 480, bpp = yuyv ? 2 : 1, n_frames = 60;
  ASSERT_TRUE(contains(ctl(cap_dev, "-i 3"), "HDMI"));
  ASSERT_TRUE(contains(ctl(out_dev, "-o 1"), "Output set to 1"));
  (void)ctl(cap_dev, "--set-ctrl loop_video=1,osd_text_mode=2");
  for (const char* d : {cap_dev, out_dev}) {
    (void)ctl(d, "--set-dv-bt-timings index=0");  // 640x480p59.94
  }
  (void)ctl(out_dev, std::string("--set-fmt-video-out=width=640,height=480,pixelformat=") + fourcc);
  auto y_of = [](std::uint64_t k, std::uint32_t x, std::uint32_t y) {
    return static_cast<std::uint8_t>(16U + (k * 37U + x + 3U * y) % 220U);  // avoid 0/255 clipping
  };
  {
    std::ofstream inj("/tmp/inject.raw", std::ios::binary);
    std::vector<std::uint8_t> frame(std::size_t{w} * h * bpp);
    for (std::uint64_t k = 0; k < n_frames; ++k) {
      for (std::uint32_t y = 0; y < h; ++y) {
        for (std::uint32_t x = 0; x < w; ++x) {
          std::uint8_t v = y_of(k, x, y);
          if (y == 0 && x < 8) v = static_cast<std::uint8_t>(16U + ((k >> (4U * (x % 2U))) & 0xFU) * 13U);
          if (yuyv) {
            frame[(std::size_t{y} * w + x) * 2] = v;
            frame[(std::size_t{y} * w + x) * 2 + 1] = 128;  // U, V neutral
          } else {
            frame[std::size_t{y} * w + x] = v;
          }
        }
      }
      inj.write(reinterpret_cast<const char*>(frame.data()), static_cast<std::streamsize>(frame.size()));
    }
  }
  ASSERT_EQ(sh(std::string(v4l2_ctl) + " -d " + out_dev +
               " --stream-out-mmap --stream-from=/tmp/inject.raw --stream-loop > /tmp/out.log 2>&1 & echo $! > "
               "/tmp/out.pid"),
            0);
  usleep(500'000);
  V4l2CameraConfig c = camera_config(format, w, h, 60.0);  // 59.94 within the 1 % tolerance
  V4l2Camera cam(c);
  ASSERT_EQ(cam.start(), hal::IoStatus::ok) << cam.last_error();
  EXPECT_NEAR(cam.frame_rate_fps(), 59.94, 0.01);
  // Counter nibbles are in bytes 0 (low) and 1 (high) of row 0, as 16 + nibble * 13.
  auto counter_of = [](const std::uint8_t* p) -> int {
    const int lo = p[0] - 16, hi = p[1] - 16;
    if (lo < 0 || hi < 0 || lo % 13 != 0 || hi % 13 != 0) return -1;
    return lo / 13 + 16 * (hi / 13);
  };
  int prev = -1, repeats = 0, skipped = 0, backwards = 0, mismatched = 0;
  std::set<int> seen;
  std::uint64_t prev_seq = 0;
  for (int k = 0; k < 100; ++k) {
    hal::Frame f;
    ASSERT_EQ(cam.acquire(f, 2000 * ms), hal::IoStatus::ok) << cam.last_error();
    ASSERT_EQ(f.info.format, hal::PixelFormat::grey8);
    const int ctr = counter_of(f.data);
    ASSERT_GE(ctr, 0) << "frame " << k << " carries no counter: not an injected frame";
    ASSERT_LT(ctr, static_cast<int>(n_frames));
    for (std::uint32_t y = 1; y < h; y += 37) {
      for (std::uint32_t x = 0; x < w; x += 29) {
        mismatched += f.data[std::size_t{y} * f.info.stride_bytes + x] != y_of(static_cast<std::uint64_t>(ctr), x, y);
      }
    }
    if (prev >= 0) {
      const int step = (ctr - prev + static_cast<int>(n_frames)) % static_cast<int>(n_frames);
      if (step == 0) {
        ++repeats;
      } else if (step > static_cast<int>(n_frames) / 2) {
        ++backwards;
      } else {
        skipped += step - 1;
      }
      EXPECT_GT(f.info.seq, prev_seq);
    }
    prev = ctr;
    prev_seq = f.info.seq;
    seen.insert(ctr);
    cam.release(f.buffer_index);
  }
  (void)sh("kill $(cat /tmp/out.pid) 2>/dev/null; sleep 0.2");
  const V4l2CameraStats s = cam.detailed_stats();
  std::printf("%s loopback: 100 frames, %zu distinct injected frames, %d repeated, %d injected frames skipped, "
              "%d backwards, %llu capture drops, %llu conversions, %d pixel mismatches\n",
              fourcc, seen.size(), repeats, skipped, backwards, static_cast<unsigned long long>(s.hal.dropped),
              static_cast<unsigned long long>(s.conversions), mismatched);
  EXPECT_EQ(mismatched, 0) << "bit-exact loopback";
  EXPECT_EQ(backwards, 0) << "delivered in order";
  EXPECT_GE(seen.size(), 30U) << "the output advanced while we captured";
  EXPECT_EQ(s.conversions, yuyv ? 100U : 0U);
  cam.stop();
  (void)ctl(cap_dev, "--set-ctrl loop_video=0");
}

TEST_F(V4l2Hil, InjectedGreyFramesArriveInOrder) { loopback(hal::PixelFormat::grey8); }
TEST_F(V4l2Hil, InjectedYuyvFramesArriveInOrderAsGrey) { loopback(hal::PixelFormat::yuyv); }

// vivid's "disconnect" control marks its nodes unregistered as a USB unplug does: every ioctl
// fails with ENODEV. vivid registers them again once a single node is left in use and its last
// file handle closes; so the button is pressed through the output node (v4l2-ctl's handle there
// keeps two nodes in use until it exits) and the reconnect happens when the driver, on ENODEV,
// closes the capture node. The driver's reopen (back-off 20 ms first) then streams again.
TEST_F(V4l2Hil, RecoversFromAnUnplugByReopening) {
  V4l2Camera cam(camera_config(hal::PixelFormat::grey8, 640, 480, 25.0));
  ASSERT_EQ(cam.start(), hal::IoStatus::ok) << cam.last_error();
  hal::Frame f;
  ASSERT_EQ(cam.acquire(f, 2000 * ms), hal::IoStatus::ok);
  const std::uint64_t seq_before = f.info.seq;
  cam.release(f.buffer_index);
  const std::string press = ctl(out_dev, "--set-ctrl disconnect=1 && echo pressed");
  EXPECT_TRUE(contains(press, "pressed")) << press;
  const std::int64_t t_press = rt::monotonic_now_ns();
  hal::IoStatus st = hal::IoStatus::ok;
  int frames_after = 0;
  for (; frames_after < 20; ++frames_after) {
    st = cam.acquire(f, 500 * ms);
    if (st != hal::IoStatus::ok) break;
    cam.release(f.buffer_index);
  }
  const std::int64_t t_lost = rt::monotonic_now_ns();
  std::printf("vivid: %s", run("dmesg | grep -o 'vivid-000: [dr][ie].*connect' | tail -2 | tr '\\n' ' '").c_str());
  std::printf("\nafter disconnect (%.1f ms): %d frames, then %s (%s)\n", rt::ms_from_ns(t_lost - t_press),
              frames_after, hal::to_string(st), cam.last_error().c_str());
  EXPECT_EQ(st, hal::IoStatus::no_device) << hal::to_string(st);
  EXPECT_EQ(frames_after, 0) << "the first acquire after the unplug reports it";
  EXPECT_TRUE(contains(cam.last_error(), "ENODEV")) << cam.last_error();
  std::int64_t t_back = 0;
  for (int k = 0; k < 40; ++k) {
    st = cam.acquire(f, 250 * ms);
    if (st == hal::IoStatus::ok) {
      t_back = rt::monotonic_now_ns();
      break;
    }
  }
  ASSERT_EQ(st, hal::IoStatus::ok) << cam.last_error();
  EXPECT_GT(f.info.seq, seq_before) << "the frame counter continues";
  cam.release(f.buffer_index);
  for (int k = 0; k < 10; ++k) {
    ASSERT_EQ(cam.acquire(f, 2000 * ms), hal::IoStatus::ok);
    cam.release(f.buffer_index);
  }
  const V4l2CameraStats s = cam.detailed_stats();
  std::printf("device lost -> first frame of the reopened stream %.0f ms later\n", rt::ms_from_ns(t_back - t_lost));
  print_stats("reconnect", cam);
  EXPECT_EQ(s.hal.reopens, 1U);
  EXPECT_EQ(s.device_lost, 1U);
  EXPECT_EQ(s.reopen_attempts, s.reopen_failures + 1U);
}

}  // namespace
}  // namespace vio::drivers
