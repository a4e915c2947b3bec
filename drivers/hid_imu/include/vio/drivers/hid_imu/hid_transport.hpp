#pragma once
// HidTransport: the system side of HidImu (open, read an input report, get a feature report,
// clock), so host tests can script a device that unplugs, stalls or sends garbage. The real one
// is HidapiTransport (hidapi's hidraw backend).
#include <cstdint>
#include <span>
#include <string>

struct hid_device_;  // hidapi's opaque device

namespace vio::drivers {

// Which device: a hidraw node, or the first device with this USB vendor:product (and serial).
struct HidDeviceSpec {
  std::string path;            // "/dev/hidraw0"; empty: by ids
  std::uint16_t vendor_id = 0;
  std::uint16_t product_id = 0;
  std::string serial;          // empty: any
};

// "/dev/hidraw3" or "VVVV:PPPP[:SERIAL]" (hex ids, e.g. "1209:a1b0:IMU-0042"). Throws
// std::invalid_argument naming the text and what was expected.
HidDeviceSpec parse_hid_device_spec(const std::string& text);
std::string to_string(const HidDeviceSpec& spec);

class HidTransport {
 public:
  virtual ~HidTransport() = default;
  // Opens the device; false with a reason in `error` when it is absent or refuses. May allocate
  // (only start() and reconnects call it).
  virtual bool open(const HidDeviceSpec& spec, std::string& error) = 0;
  virtual void close() noexcept = 0;
  // One input report, report id first: its size; 0 when none came within timeout_ms (0 = poll);
  // -1 when the device failed or went away (then close() and open() again).
  virtual int read(std::span<std::uint8_t> buf, int timeout_ms) noexcept = 0;
  // GET_REPORT(Feature) for the id in buf[0]: bytes returned (report id included), -1 on error.
  virtual int get_feature(std::span<std::uint8_t> buf) noexcept = 0;
  // CLOCK_MONOTONIC, and an absolute sleep on it (a fake clock in tests).
  [[nodiscard]] virtual std::int64_t now_ns() const noexcept = 0;
  virtual void sleep_until_ns(std::int64_t t_ns) noexcept = 0;
};

// hidapi 0.13, hidraw backend (libhidapi-hidraw): hid_open_path / hid_open(vid, pid, serial),
// hid_read_timeout, hid_get_feature_report. hid_read_timeout allocates nothing on success; its
// error path records a message (allocates), as do open and close.
class HidapiTransport final : public HidTransport {
 public:
  HidapiTransport();
  ~HidapiTransport() override;
  HidapiTransport(const HidapiTransport&) = delete;
  HidapiTransport& operator=(const HidapiTransport&) = delete;

  bool open(const HidDeviceSpec& spec, std::string& error) override;
  void close() noexcept override;
  int read(std::span<std::uint8_t> buf, int timeout_ms) noexcept override;
  int get_feature(std::span<std::uint8_t> buf) noexcept override;
  [[nodiscard]] std::int64_t now_ns() const noexcept override;
  void sleep_until_ns(std::int64_t t_ns) noexcept override;

 private:
  ::hid_device_* dev_ = nullptr;
};

}  // namespace vio::drivers
