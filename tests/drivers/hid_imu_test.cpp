// HidImu against a scripted HidTransport: start-up, scales, batching, timeouts, unplug and replug
// with back-off, and no allocation in the steady state.
#include <gtest/gtest.h>

#include <array>
#include <cstring>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include "vio/drivers/hid_imu/hid_imu.hpp"
#include "vio/rt/alloc_guard.hpp"

namespace vio::drivers {
namespace {

constexpr std::int64_t ms = 1'000'000;

// A device on manual time. Reports are queued with the host time at which they arrive; read()
// advances time to the next arrival within its timeout.
struct FakeHid final : HidTransport {
  struct Report {
    std::int64_t at_ns;
    std::vector<std::uint8_t> bytes;
  };
  std::int64_t now = 1000 * ms;
  bool present = true;
  bool answer_feature = true;
  bool opened = false;
  int opens = 0;
  std::int64_t unplug_at_ns = -1;  // reads fail from then on (and present becomes false)
  std::vector<std::int64_t> open_attempts_ns;
  std::deque<Report> queue;
  HidImuDeviceConfig scales{1, 200, 1'000'000, 10'000'000};  // 1 mrad/s, 0.01 m/s^2 per LSB

  bool open(const HidDeviceSpec& spec, std::string& error) override {
    open_attempts_ns.push_back(now);
    if (!present) {
      error = "HID device " + to_string(spec) + " not found";
      return false;
    }
    opened = true;
    ++opens;
    return true;
  }
  void close() noexcept override { opened = false; }
  int read(std::span<std::uint8_t> buf, int timeout_ms) noexcept override {
    if (!opened) return -1;
    const std::int64_t until = now + static_cast<std::int64_t>(timeout_ms) * ms;
    if (unplug_at_ns >= 0 && unplug_at_ns <= until && (queue.empty() || queue.front().at_ns > unplug_at_ns)) {
      now = std::max(now, unplug_at_ns);
      present = false;
      unplug_at_ns = -1;
      queue.clear();
      return -1;
    }
    if (queue.empty() || queue.front().at_ns > until) {
      now = until;
      return 0;
    }
    now = std::max(now, queue.front().at_ns);
    const auto& b = queue.front().bytes;
    const std::size_t n = std::min(b.size(), buf.size());
    std::memcpy(buf.data(), b.data(), n);
    queue.pop_front();
    return static_cast<int>(n);
  }
  int get_feature(std::span<std::uint8_t> buf) noexcept override {
    if (!opened || !answer_feature || buf[0] != kHidImuConfigReportId) return -1;
    const auto b = encode_hid_imu_config(scales);
    std::memcpy(buf.data(), b.data(), b.size());
    return static_cast<int>(b.size());
  }
  std::int64_t now_ns() const noexcept override { return now; }
  void sleep_until_ns(std::int64_t t) noexcept override { now = std::max(now, t); }

  // Queues sample `counter` at device time counter * 5 ms, arriving at `at` (+ latency).
  void sample(std::uint16_t counter, std::int64_t at_ns) {
    HidImuRawSample r;
    r.counter = counter;
    r.device_time_us = 5000U * counter;
    r.gyro = {static_cast<std::int16_t>(counter), 0, 0};
    r.accel = {0, 0, 981};
    r.temperature_centi_c = 3000;
    const auto b = encode_hid_imu_sample(r);
    queue.push_back({at_ns, std::vector<std::uint8_t>(b.begin(), b.end())});
  }
};

struct Rig {
  FakeHid* hid;
  std::unique_ptr<HidImu> imu;
};

Rig rig(HidImuConfig c = {}) {
  if (c.device.empty()) c.device = "1209:a1b0:IMU-1";
  auto t = std::make_unique<FakeHid>();
  FakeHid* p = t.get();
  return {p, std::make_unique<HidImu>(c, std::move(t))};
}

TEST(HidImu, ReadsScalesAndBatchesQueuedReports) {
  Rig r = rig();
  std::array<hal::ImuSample, 8> out{};
  std::size_t n = 99;
  EXPECT_EQ(r.imu->read(out, n, 0), hal::IoStatus::not_started);
  EXPECT_EQ(n, 0U);
  ASSERT_EQ(r.imu->start(), hal::IoStatus::ok);
  EXPECT_EQ(r.imu->device_config().odr_hz, 200);
  const std::int64_t t0 = r.hid->now;
  for (std::uint16_t k = 0; k < 5; ++k) r.hid->sample(k, t0 + 5 * ms * k + 200'000);
  r.hid->now = t0 + 25 * ms;  // the reader comes late: everything is queued
  ASSERT_EQ(r.imu->read(out, n, 0), hal::IoStatus::ok);
  ASSERT_EQ(n, 5U);
  for (std::size_t k = 0; k < n; ++k) {
    EXPECT_EQ(out[k].seq, k);
    EXPECT_DOUBLE_EQ(out[k].gyro_rps[0], static_cast<double>(k) * 1e-3);
    EXPECT_DOUBLE_EQ(out[k].accel_mps2[2], 9.81);
    if (k > 0) {
      EXPECT_EQ(out[k].t_ns - out[k - 1].t_ns, 5 * ms) << "device clock spacing, not receive times";
    }
  }
  EXPECT_EQ(r.imu->read(out, n, 0), hal::IoStatus::timeout);
  EXPECT_EQ(r.imu->read(out, n, 20 * ms), hal::IoStatus::timeout);
  EXPECT_EQ(r.hid->now, t0 + 45 * ms) << "waited out its timeout";
  EXPECT_EQ(r.imu->stats().samples, 5U);
  EXPECT_EQ(r.imu->read(std::span<hal::ImuSample>{}, n, 0), hal::IoStatus::bad_data);
}

TEST(HidImu, CountsLostSamples) {
  Rig r = rig();
  ASSERT_EQ(r.imu->start(), hal::IoStatus::ok);
  const std::int64_t t0 = r.hid->now;
  for (const std::uint16_t k : std::array<std::uint16_t, 5>{0, 1, 2, 6, 7}) r.hid->sample(k, t0 + 5 * ms * k);
  std::array<hal::ImuSample, 8> out{};
  std::size_t n = 0;
  ASSERT_EQ(r.imu->read(out, n, 100 * ms), hal::IoStatus::ok);
  ASSERT_EQ(n, 1U) << "returns as soon as the first sample is there (the rest arrive later)";
  std::size_t total = n;
  while (total < 5) {
    ASSERT_EQ(r.imu->read(out, n, 100 * ms), hal::IoStatus::ok);
    total += n;
  }
  EXPECT_EQ(out[n - 1].seq, 7U);
  EXPECT_EQ(r.imu->stats().dropped, 3U);
}

TEST(HidImu, StartFailsClearlyWithoutDeviceOrScales) {
  Rig r = rig();
  r.hid->present = false;
  EXPECT_EQ(r.imu->start(), hal::IoStatus::no_device);
  EXPECT_NE(r.imu->last_error().find("1209:a1b0:IMU-1"), std::string::npos) << r.imu->last_error();
  r.hid->present = true;
  r.hid->answer_feature = false;
  EXPECT_EQ(r.imu->start(), hal::IoStatus::bad_data);
  EXPECT_NE(r.imu->last_error().find("feature report 0x02"), std::string::npos) << r.imu->last_error();
  EXPECT_FALSE(r.hid->opened) << "closed again";

  HidImuConfig c;
  c.scales = HidImuDeviceConfig{1, 100, 2'000'000, 3'000'000};
  Rig r2 = rig(c);
  r2.hid->answer_feature = false;
  ASSERT_EQ(r2.imu->start(), hal::IoStatus::ok) << "configured scales need no feature report";
  EXPECT_EQ(r2.imu->device_config().gyro_scale_nrad_s, 2'000'000U);
}

TEST(HidImu, BadConfigurationThrows) {
  HidImuConfig c;
  c.device = "12345:1";
  EXPECT_THROW(HidImu(c, std::make_unique<FakeHid>()), std::invalid_argument);
  c.device = "1209:zz";
  EXPECT_THROW(HidImu(c, std::make_unique<FakeHid>()), std::invalid_argument);
  c.device = "1209:0001:";
  EXPECT_THROW(HidImu(c, std::make_unique<FakeHid>()), std::invalid_argument);
  c.device = "/dev/hidraw0";
  c.reopen_backoff_min_ns = 0;
  EXPECT_THROW(HidImu(c, std::make_unique<FakeHid>()), std::invalid_argument);
  const HidDeviceSpec s = parse_hid_device_spec("1209:A1b0:SER:with:colons");
  EXPECT_EQ(s.vendor_id, 0x1209);
  EXPECT_EQ(s.product_id, 0xA1B0);
  EXPECT_EQ(s.serial, "SER:with:colons");
  EXPECT_EQ(parse_hid_device_spec("/dev/hidraw3").path, "/dev/hidraw3");
}

TEST(HidImu, UnplugThenReplugRecoversWithBackoff) {
  HidImuConfig c;
  c.reopen_backoff_min_ns = 10 * ms;
  c.reopen_backoff_max_ns = 40 * ms;
  Rig r = rig(c);
  ASSERT_EQ(r.imu->start(), hal::IoStatus::ok);
  const std::int64_t t0 = r.hid->now;
  for (std::uint16_t k = 0; k < 3; ++k) r.hid->sample(k, t0 + 5 * ms * k);
  r.hid->unplug_at_ns = t0 + 12 * ms;
  std::array<hal::ImuSample, 4> out{};
  std::size_t n = 0;
  std::size_t got = 0;
  hal::IoStatus st = hal::IoStatus::ok;
  while ((st = r.imu->read(out, n, 100 * ms)) == hal::IoStatus::ok) got += n;
  EXPECT_EQ(got, 3U);
  ASSERT_EQ(st, hal::IoStatus::no_device);
  EXPECT_EQ(r.imu->stats().read_errors, 1U);
  // Absent for 200 ms: reads wait out their timeout and report no_device; probes back off
  // 10, 20, 40, 40 ms ...
  const std::int64_t gone = r.hid->now;
  EXPECT_EQ(r.imu->read(out, n, 100 * ms), hal::IoStatus::no_device);
  EXPECT_EQ(r.hid->now, gone + 100 * ms);
  EXPECT_EQ(r.imu->read(out, n, 100 * ms), hal::IoStatus::no_device);
  const auto& a = r.hid->open_attempts_ns;
  ASSERT_GE(a.size(), 5U);
  EXPECT_EQ(a[1] - gone, 10 * ms);
  EXPECT_EQ(a[2] - a[1], 20 * ms);
  EXPECT_EQ(a[3] - a[2], 40 * ms);
  EXPECT_EQ(a[4] - a[3], 40 * ms) << "capped at reopen_backoff_max_ns";
  // Back, rebooted: its counter and clock restart at 0.
  r.hid->present = true;
  const std::int64_t back = r.hid->now;
  for (std::uint16_t k = 0; k < 3; ++k) r.hid->sample(k, back + 50 * ms + 5 * ms * k);
  std::int64_t last_t = out[0].t_ns;
  got = 0;
  while (got < 3) {
    ASSERT_EQ(r.imu->read(out, n, 200 * ms), hal::IoStatus::ok);
    for (std::size_t k = 0; k < n; ++k) {
      EXPECT_GT(out[k].t_ns, last_t);
      last_t = out[k].t_ns;
    }
    got += n;
  }
  const HidImuStats s = r.imu->detailed_stats();
  EXPECT_EQ(s.disconnects, 1U);
  EXPECT_EQ(s.reopens, 1U);
  EXPECT_GE(s.reopen_failures, 4U);
  EXPECT_EQ(s.hal.samples, 6U);
  EXPECT_EQ(s.hal.dropped, 0U);
  EXPECT_EQ(r.hid->opens, 2);
}

TEST(HidImu, SteadyStateReadsAllocateNothing) {
  Rig r = rig();
  ASSERT_EQ(r.imu->start(), hal::IoStatus::ok);
  const std::int64_t t0 = r.hid->now;
  for (std::uint16_t k = 0; k < 400; ++k) r.hid->sample(k, t0 + 5 * ms * k + 100'000 * (k % 7));
  std::array<hal::ImuSample, 16> out{};
  std::size_t n = 0;
  std::size_t got = 0;
  std::size_t allocations = 0;
  while (got < 400) {
    // The fake's deque frees as it pops: count the driver's read path only, per call.
    rt::AllocGuard guard;
    const hal::IoStatus s = r.imu->read(out, n, 10 * ms);
    ASSERT_EQ(s, hal::IoStatus::ok);
    got += n;
    allocations += guard.allocations();
  }
  EXPECT_EQ(allocations, 0U);
  EXPECT_EQ(r.imu->stats().samples, 400U);
}

}  // namespace
}  // namespace vio::drivers
