// HidImu against the kernel's HID stack in a qemu guest (tests/hil/run-guest.sh, modules uhid and
// hid-generic): this test creates a virtual IMU through /dev/uhid with the format's own report
// descriptor (the kernel parses it; hid-generic binds; hidraw exposes it), answers the feature
// report, and emits input reports at 200 Hz with a known pattern and a device clock running 500 ppm
// fast that wraps its 32-bit microsecond counter one second in. HidImu reads them through hidapi's
// hidraw backend. Under TCG emulation timings only show that the calls work.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <linux/uhid.h>
#include <poll.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "vio/drivers/hid_imu/hid_imu.hpp"
#include "vio/drivers/hid_imu/hid_imu_descriptor.hpp"
#include "vio/rt/alloc_guard.hpp"
#include "vio/rt/clock.hpp"

namespace vio::drivers {
namespace {

namespace fs = std::filesystem;
constexpr std::int64_t ms = 1'000'000;
constexpr std::uint16_t kVid = 0x1209;
constexpr std::uint16_t kPid = 0xA1B0;
constexpr const char* kSerial = "VIO-HIL-1";
constexpr double kDeviceDriftPpm = 500.0;
constexpr std::uint32_t kDeviceTimeBaseUs = 0xFFF0'0000U;  // wraps ~1.05 s in

const HidImuDeviceConfig kScales{1, 200, 1064225, 4788403};

HidImuRawSample pattern(std::uint16_t counter, std::uint32_t t_us) {
  HidImuRawSample r;
  r.counter = counter;
  r.device_time_us = t_us;
  const auto k = static_cast<std::int16_t>(counter % 1000);
  r.gyro = {k, static_cast<std::int16_t>(-k), 1234};
  r.accel = {-100, 200, 2048};
  r.temperature_centi_c = static_cast<std::int16_t>(2500 + counter % 100);
  return r;
}

// A virtual USB IMU on /dev/uhid. A thread answers the kernel (GET_REPORT for the feature report)
// and sends one input report every 5 ms.
class VirtualImu {
 public:
  VirtualImu() { create(); }
  ~VirtualImu() {
    stop_emitting();
    destroy();
  }
  bool ok() const { return fd_ >= 0; }

  void create() {
    fd_ = ::open("/dev/uhid", O_RDWR | O_CLOEXEC);
    if (fd_ < 0) return;
    uhid_event ev{};
    ev.type = UHID_CREATE2;
    std::snprintf(reinterpret_cast<char*>(ev.u.create2.name), sizeof ev.u.create2.name, "vio virtual IMU");
    std::snprintf(reinterpret_cast<char*>(ev.u.create2.uniq), sizeof ev.u.create2.uniq, "%s", kSerial);
    std::memcpy(ev.u.create2.rd_data, kHidImuReportDescriptor.data(), kHidImuReportDescriptor.size());
    ev.u.create2.rd_size = static_cast<std::uint16_t>(kHidImuReportDescriptor.size());
    ev.u.create2.bus = BUS_USB;
    ev.u.create2.vendor = kVid;
    ev.u.create2.product = kPid;
    if (!send(ev)) {
      ::close(fd_);
      fd_ = -1;
      return;
    }
    t0_ns_ = rt::monotonic_now_ns();
    counter_ = 0;
    run_ = true;
    thread_ = std::thread([this] { loop(); });
    // Wait until hid-generic bound and the hidraw node exists.
    for (int i = 0; i < 200 && hidraw_path().empty(); ++i) (void)rt::sleep_for_ns(10 * ms);
  }
  void destroy() {
    run_ = false;
    if (thread_.joinable()) thread_.join();
    if (fd_ >= 0) {
      uhid_event ev{};
      ev.type = UHID_DESTROY;
      (void)send(ev);
      ::close(fd_);
      fd_ = -1;
    }
  }
  void start_emitting() { emit_ = true; }
  void stop_emitting() { emit_ = false; }
  // Counters in [from, to) are skipped (lost on the device side).
  void skip_counters(std::uint16_t from, std::uint16_t to) {
    std::lock_guard<std::mutex> lock(mu_);
    skips_.push_back({from, to});
  }
  std::uint16_t counter() const { return counter_.load(); }
  // CLOCK_MONOTONIC at which report `counter` was written (0 if not yet).
  std::int64_t emitted_at(std::uint16_t counter) const {
    std::lock_guard<std::mutex> lock(mu_);
    return counter < emitted_.size() ? emitted_[counter] : 0;
  }
  int feature_requests() const { return feature_requests_.load(); }

  static std::string hidraw_path() {
    if (!fs::exists("/sys/class/hidraw")) return "";
    for (const auto& e : fs::directory_iterator("/sys/class/hidraw")) {
      std::ifstream ue(e.path() / "device" / "uevent");
      std::string line;
      while (std::getline(ue, line)) {
        if (line == std::string("HID_UNIQ=") + kSerial) return "/dev/" + e.path().filename().string();
      }
    }
    return "";
  }

 private:
  bool send(const uhid_event& ev) { return ::write(fd_, &ev, sizeof ev) == static_cast<ssize_t>(sizeof ev); }

  void loop() {
    std::int64_t next = rt::monotonic_now_ns();
    while (run_) {
      pollfd p{fd_, POLLIN, 0};
      const std::int64_t wait_ns = std::max<std::int64_t>(0, next - rt::monotonic_now_ns());
      const timespec ts = rt::timespec_from_ns(wait_ns);
      if (::ppoll(&p, 1, &ts, nullptr) > 0) {
        uhid_event in{};
        if (::read(fd_, &in, sizeof in) > 0 && in.type == UHID_GET_REPORT) {
          uhid_event r{};
          r.type = UHID_GET_REPORT_REPLY;
          r.u.get_report_reply.id = in.u.get_report.id;
          if (in.u.get_report.rnum == kHidImuConfigReportId && in.u.get_report.rtype == UHID_FEATURE_REPORT) {
            const auto b = encode_hid_imu_config(kScales);
            std::memcpy(r.u.get_report_reply.data, b.data(), b.size());
            r.u.get_report_reply.size = static_cast<std::uint16_t>(b.size());
            ++feature_requests_;
          } else {
            r.u.get_report_reply.err = EIO;
          }
          (void)send(r);
        }
        continue;
      }
      next += 5 * ms;
      if (!emit_) continue;
      std::uint16_t c = counter_.load();
      {
        std::lock_guard<std::mutex> lock(mu_);
        for (const auto& s : skips_) {
          if (c >= s.first && c < s.second) c = s.second;
        }
      }
      const std::int64_t now = rt::monotonic_now_ns();
      const auto dev_us = static_cast<std::uint32_t>(
          kDeviceTimeBaseUs +
          static_cast<std::uint64_t>(std::llround(static_cast<double>(now - t0_ns_) * (1.0 + kDeviceDriftPpm * 1e-6) / 1e3)));
      uhid_event r{};
      r.type = UHID_INPUT2;
      const auto b = encode_hid_imu_sample(pattern(c, dev_us));
      std::memcpy(r.u.input2.data, b.data(), b.size());
      r.u.input2.size = static_cast<std::uint16_t>(b.size());
      {
        std::lock_guard<std::mutex> lock(mu_);
        if (emitted_.size() <= c) emitted_.resize(c + 1U, 0);
        emitted_[c] = now;
      }
      (void)send(r);
      counter_ = static_cast<std::uint16_t>(c + 1);
    }
  }

  int fd_ = -1;
  std::int64_t t0_ns_ = 0;
  std::atomic<bool> run_{false};
  std::atomic<bool> emit_{false};
  std::atomic<std::uint16_t> counter_{0};
  std::atomic<int> feature_requests_{0};
  mutable std::mutex mu_;
  std::vector<std::pair<std::uint16_t, std::uint16_t>> skips_;
  std::vector<std::int64_t> emitted_;
  std::thread thread_;
};

class HidImuHil : public ::testing::Test {
 protected:
  void SetUp() override {
    if (geteuid() != 0 || !fs::exists("/dev/uhid")) {
      GTEST_SKIP() << "needs root and /dev/uhid (module uhid): run through tests/hil/run-guest.sh";
    }
  }
};

HidImuConfig config(const std::string& device = "1209:a1b0:VIO-HIL-1") {
  HidImuConfig c;
  c.device = device;
  c.reopen_backoff_min_ns = 20 * ms;
  c.reopen_backoff_max_ns = 200 * ms;
  return c;
}

void expect_pattern(const hal::ImuSample& s, std::uint16_t counter) {
  const HidImuRawSample r = pattern(counter, 0);
  EXPECT_NEAR(s.gyro_rps[0], r.gyro[0] * 1.064225e-3, 1e-9);
  EXPECT_NEAR(s.gyro_rps[1], r.gyro[1] * 1.064225e-3, 1e-9);
  EXPECT_NEAR(s.gyro_rps[2], 1234 * 1.064225e-3, 1e-9);
  EXPECT_NEAR(s.accel_mps2[0], -100 * 4.788403e-3, 1e-9);
  EXPECT_NEAR(s.accel_mps2[2], 2048 * 4.788403e-3, 1e-9);
  EXPECT_FLOAT_EQ(s.temperature_c, static_cast<float>(r.temperature_centi_c) * 0.01F);
}

TEST_F(HidImuHil, StreamsValuesCountersAndDeviceClockTimestamps) {
  VirtualImu dev;
  ASSERT_TRUE(dev.ok());
  const std::string path = VirtualImu::hidraw_path();
  ASSERT_FALSE(path.empty()) << "no hidraw node for the uhid device";
  std::printf("virtual IMU at %s\n", path.c_str());
  HidImu imu(config());
  ASSERT_EQ(imu.start(), hal::IoStatus::ok) << imu.last_error();
  EXPECT_EQ(dev.feature_requests(), 1) << "scales read from the feature report";
  EXPECT_EQ(imu.device_config().gyro_scale_nrad_s, kScales.gyro_scale_nrad_s);
  dev.start_emitting();

  std::array<hal::ImuSample, 32> out{};
  std::size_t n = 0;
  std::vector<hal::ImuSample> all;
  std::size_t allocations = 0;
  const std::int64_t t_end = rt::monotonic_now_ns() + 6000 * ms;
  while (rt::monotonic_now_ns() < t_end) {
    rt::AllocGuard guard;
    const hal::IoStatus s = imu.read(out, n, 100 * ms);
    allocations += guard.allocations();
    ASSERT_EQ(s, hal::IoStatus::ok);
    all.insert(all.end(), out.begin(), out.begin() + static_cast<std::ptrdiff_t>(n));
  }
  ASSERT_GT(all.size(), 600U) << "200 Hz for 6 s (TCG may be slower)";
  std::vector<double> err_us;
  for (std::size_t k = 0; k < all.size(); ++k) {
    const auto counter = static_cast<std::uint16_t>(all[k].seq);  // no restarts: seq = counter
    expect_pattern(all[k], counter);
    if (k > 0) {
      EXPECT_EQ(all[k].seq, all[k - 1].seq + 1);
      EXPECT_GT(all[k].t_ns, all[k - 1].t_ns);
    }
    if (all[k].t_ns - all.front().t_ns > 2000 * ms) {
      err_us.push_back(rt::us_from_ns(all[k].t_ns - dev.emitted_at(counter)));
    }
  }
  std::sort(err_us.begin(), err_us.end());
  const HidImuStats st = imu.detailed_stats();
  std::printf("%zu samples; t_ns - emission after 2 s: min %.0f us, median %.0f us, max %.0f us; drift %.1f ppm "
              "(device %+.0f ppm); device time wrapped: %s\n",
              all.size(), err_us.front(), err_us[err_us.size() / 2], err_us.back(), st.drift_ppm, kDeviceDriftPpm,
              all.size() > 220 ? "yes" : "no");
  EXPECT_GT(err_us.front(), -2000.0);
  EXPECT_LT(err_us.back(), 3000.0) << "stamps follow the device clock, within the least latency";
  EXPECT_NEAR(st.drift_ppm, -kDeviceDriftPpm / (1.0 + kDeviceDriftPpm * 1e-6), 100.0);
  EXPECT_EQ(st.hal.dropped, 0U);
  EXPECT_EQ(st.hal.rejected, 0U);
  EXPECT_EQ(st.stream.device_restarts, 0U) << "the 32-bit device time wrap is no restart";
  EXPECT_EQ(allocations, 0U) << "steady-state reads through hidapi allocate nothing";
}

TEST_F(HidImuHil, SkippedCountersAreCountedAsDropped) {
  VirtualImu dev;
  ASSERT_TRUE(dev.ok());
  HidImu imu(config(VirtualImu::hidraw_path()));  // by hidraw path this time
  ASSERT_EQ(imu.start(), hal::IoStatus::ok) << imu.last_error();
  dev.skip_counters(100, 105);
  dev.skip_counters(200, 202);
  dev.start_emitting();
  std::array<hal::ImuSample, 32> out{};
  std::size_t n = 0;
  std::uint64_t last_seq = 0;
  std::set<std::uint64_t> gaps_at;
  while (last_seq < 300) {
    ASSERT_EQ(imu.read(out, n, 500 * ms), hal::IoStatus::ok);
    for (std::size_t k = 0; k < n; ++k) {
      if (out[k].seq > 0 && out[k].seq != last_seq + 1 && last_seq > 0) gaps_at.insert(out[k].seq);
      last_seq = out[k].seq;
    }
  }
  EXPECT_EQ(imu.stats().dropped, 7U);
  EXPECT_EQ(gaps_at, (std::set<std::uint64_t>{105, 202}));
}

TEST_F(HidImuHil, WrongSerialIsNoDeviceWithAClearReason) {
  VirtualImu dev;
  ASSERT_TRUE(dev.ok());
  HidImu imu(config("1209:a1b0:OTHER"));
  EXPECT_EQ(imu.start(), hal::IoStatus::no_device);
  EXPECT_NE(imu.last_error().find("1209:a1b0:OTHER"), std::string::npos) << imu.last_error();
  std::printf("%s\n", imu.last_error().c_str());
}

TEST_F(HidImuHil, UnplugAndReplugRecovers) {
  VirtualImu dev;
  ASSERT_TRUE(dev.ok());
  HidImu imu(config());
  ASSERT_EQ(imu.start(), hal::IoStatus::ok) << imu.last_error();
  dev.start_emitting();
  std::array<hal::ImuSample, 32> out{};
  std::size_t n = 0;
  std::size_t before = 0;
  while (before < 100) {
    ASSERT_EQ(imu.read(out, n, 500 * ms), hal::IoStatus::ok);
    before += n;
  }
  const std::int64_t last_t = out[n - 1].t_ns;
  const std::uint64_t last_seq = out[n - 1].seq;
  dev.destroy();  // UHID_DESTROY: the hidraw node goes away
  const std::int64_t t_unplug = rt::monotonic_now_ns();
  hal::IoStatus s = hal::IoStatus::ok;
  for (int i = 0; i < 20 && s == hal::IoStatus::ok; ++i) s = imu.read(out, n, 200 * ms);
  EXPECT_EQ(s, hal::IoStatus::no_device);
  std::printf("unplug seen after %.1f ms\n", rt::ms_from_ns(rt::monotonic_now_ns() - t_unplug));
  EXPECT_EQ(imu.read(out, n, 300 * ms), hal::IoStatus::no_device) << "still absent";
  dev.create();  // UHID_CREATE2 again: a new hidraw node; counter and clock restart
  ASSERT_TRUE(dev.ok());
  dev.start_emitting();
  const std::int64_t t_replug = rt::monotonic_now_ns();
  std::size_t after = 0;
  std::int64_t first_t = 0;
  while (after < 50 && rt::monotonic_now_ns() - t_replug < 5000 * ms) {
    s = imu.read(out, n, 200 * ms);
    if (s != hal::IoStatus::ok) continue;
    if (after == 0) {
      first_t = out[0].t_ns;
      std::printf("samples again %.1f ms after the replug\n", rt::ms_from_ns(rt::monotonic_now_ns() - t_replug));
      EXPECT_GT(out[0].t_ns, last_t);
      EXPECT_EQ(out[0].seq, last_seq + 1) << "seq continues across the reopen";
    }
    for (std::size_t k = 0; k < n; ++k) {
      // Reports sent before the reopen found no reader, so the first counter read is unknown.
      EXPECT_DOUBLE_EQ(out[k].gyro_rps[0], -out[k].gyro_rps[1]);
      EXPECT_NEAR(out[k].gyro_rps[2], 1234 * 1.064225e-3, 1e-9);
      if (k > 0) {
        EXPECT_EQ(out[k].seq, out[k - 1].seq + 1);
      }
    }
    after += n;
  }
  EXPECT_GE(after, 50U);
  EXPECT_GT(first_t, t_unplug);
  const HidImuStats st = imu.detailed_stats();
  EXPECT_EQ(st.disconnects, 1U);
  EXPECT_EQ(st.reopens, 1U);
  EXPECT_GE(st.reopen_failures, 1U);
  EXPECT_EQ(dev.feature_requests(), 2) << "the new device was asked for its scales again";
}

}  // namespace
}  // namespace vio::drivers
