#include "vio/drivers/hid_imu/hid_transport.hpp"

#include <hidapi/hidapi.h>

#include <cerrno>
#include <climits>
#include <cstdio>
#include <stdexcept>

#include "vio/rt/clock.hpp"

namespace vio::drivers {
namespace {

bool parse_hex16(const std::string& s, std::uint16_t& out) {
  if (s.empty() || s.size() > 4) {
    return false;
  }
  unsigned v = 0;
  for (const char ch : s) {
    const int c = static_cast<unsigned char>(ch);
    unsigned digit = 0;
    if (c >= '0' && c <= '9') {
      digit = static_cast<unsigned>(c - '0');
    } else if (c >= 'a' && c <= 'f') {
      digit = static_cast<unsigned>(c - 'a' + 10);
    } else if (c >= 'A' && c <= 'F') {
      digit = static_cast<unsigned>(c - 'A' + 10);
    } else {
      return false;
    }
    v = v * 16U + digit;
  }
  out = static_cast<std::uint16_t>(v);
  return true;
}

std::string narrow(const wchar_t* w) {
  std::string s;
  for (; w != nullptr && *w != 0; ++w) {
    s += *w >= 0x20 && *w < 0x7F ? static_cast<char>(*w) : '?';
  }
  return s;
}

}  // namespace

HidDeviceSpec parse_hid_device_spec(const std::string& text) {
  HidDeviceSpec spec;
  if (!text.empty() && text.front() == '/') {
    spec.path = text;
    return spec;
  }
  const auto c1 = text.find(':');
  const auto c2 = c1 == std::string::npos ? std::string::npos : text.find(':', c1 + 1);
  const std::string vid = text.substr(0, c1);
  const std::string pid = c1 == std::string::npos ? "" : text.substr(c1 + 1, c2 == std::string::npos ? c2 : c2 - c1 - 1);
  if (c1 == std::string::npos || !parse_hex16(vid, spec.vendor_id) || !parse_hex16(pid, spec.product_id)) {
    throw std::invalid_argument("HID device '" + text +
                                "': expected a hidraw path (/dev/hidrawN) or VVVV:PPPP[:SERIAL] with hex ids");
  }
  if (c2 != std::string::npos) {
    spec.serial = text.substr(c2 + 1);
    if (spec.serial.empty()) {
      throw std::invalid_argument("HID device '" + text + "': empty serial after the second ':'");
    }
  }
  return spec;
}

std::string to_string(const HidDeviceSpec& spec) {
  if (!spec.path.empty()) {
    return spec.path;
  }
  char ids[16];
  std::snprintf(ids, sizeof ids, "%04x:%04x", spec.vendor_id, spec.product_id);
  return spec.serial.empty() ? std::string(ids) : std::string(ids) + ":" + spec.serial;
}

HidapiTransport::HidapiTransport() {
  if (::hid_init() != 0) {
    throw std::runtime_error("hidapi: hid_init failed: " + narrow(::hid_error(nullptr)));
  }
}

HidapiTransport::~HidapiTransport() { close(); }

bool HidapiTransport::open(const HidDeviceSpec& spec, std::string& error) {
  close();
  if (!spec.path.empty()) {
    dev_ = ::hid_open_path(spec.path.c_str());
  } else {
    std::wstring serial(spec.serial.begin(), spec.serial.end());
    dev_ = ::hid_open(spec.vendor_id, spec.product_id, spec.serial.empty() ? nullptr : serial.c_str());
  }
  if (dev_ == nullptr) {
    const int e = errno;
    error = "HID device " + to_string(spec) + " not found or not openable (" + narrow(::hid_error(nullptr)) +
            (e == EACCES ? "; no permission on /dev/hidraw*: add a udev rule" : "") + ")";
    return false;
  }
  return true;
}

void HidapiTransport::close() noexcept {
  if (dev_ != nullptr) {
    ::hid_close(dev_);
    dev_ = nullptr;
  }
}

int HidapiTransport::read(std::span<std::uint8_t> buf, int timeout_ms) noexcept {
  if (dev_ == nullptr) {
    return -1;
  }
  return ::hid_read_timeout(dev_, buf.data(), buf.size(), timeout_ms);
}

int HidapiTransport::get_feature(std::span<std::uint8_t> buf) noexcept {
  if (dev_ == nullptr) {
    return -1;
  }
  return ::hid_get_feature_report(dev_, buf.data(), buf.size());
}

std::int64_t HidapiTransport::now_ns() const noexcept { return rt::monotonic_now_ns(); }
void HidapiTransport::sleep_until_ns(std::int64_t t_ns) noexcept { (void)rt::sleep_until_ns(t_ns); }

}  // namespace vio::drivers
