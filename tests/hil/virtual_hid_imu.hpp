#pragma once
// A virtual USB IMU in the vio HID IMU format (drivers/hid_imu/README.md), created through
// /dev/uhid with the format's own report descriptor (the kernel parses it, hid-generic binds,
// hidraw exposes it): it answers the feature report with kScales and emits input reports every
// 5 ms (200 Hz) with pattern(counter) and a device clock running kDeviceDriftPpm fast that wraps its
// 32-bit microsecond counter about one second in. Shared by the HIL tests that need an IMU in the
// qemu guest (modules uhid and hid-generic): hid_imu_hil_test, firmware_live_hil_test.
#include <fcntl.h>
#include <linux/uhid.h>
#include <poll.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "vio/drivers/hid_imu/hid_imu_descriptor.hpp"
#include "vio/drivers/hid_imu/hid_imu_report.hpp"
#include "vio/rt/clock.hpp"

namespace vio::drivers::hil {

inline constexpr std::int64_t kMs = 1'000'000;
inline constexpr std::uint16_t kVid = 0x1209;
inline constexpr std::uint16_t kPid = 0xA1B0;
inline constexpr const char* kSerial = "VIO-HIL-1";
inline constexpr double kDeviceDriftPpm = 500.0;
inline constexpr std::uint32_t kDeviceTimeBaseUs = 0xFFF0'0000U;  // wraps ~1.05 s in

inline const HidImuDeviceConfig kScales{1, 200, 1064225, 4788403};

inline HidImuRawSample pattern(std::uint16_t counter, std::uint32_t t_us) {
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
    for (int i = 0; i < 200 && hidraw_path().empty(); ++i) (void)rt::sleep_for_ns(10 * kMs);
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
    if (!std::filesystem::exists("/sys/class/hidraw")) return "";
    for (const auto& e : std::filesystem::directory_iterator("/sys/class/hidraw")) {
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
      next += 5 * kMs;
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

}  // namespace vio::drivers::hil
