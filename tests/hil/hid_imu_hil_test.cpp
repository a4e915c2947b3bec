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
#include "vio/rt/alloc_guard.hpp"
#include "vio/rt/clock.hpp"
#include "virtual_hid_imu.hpp"

namespace vio::drivers {
namespace {

namespace fs = std::filesystem;
constexpr std::int64_t ms = 1'000'000;
using namespace vio::drivers::hil;  // VirtualImu, kScales, pattern(), kDeviceDriftPpm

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
