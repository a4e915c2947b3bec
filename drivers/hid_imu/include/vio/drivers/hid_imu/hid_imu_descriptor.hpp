#pragma once
// HID report descriptor of the vio HID IMU format v1 (hid_imu_report.hpp, README.md), for a board's
// USB stack (TinyUSB: tud_hid_descriptor_report_cb) and for the virtual device of the uhid test.
// Vendor-defined usage page 0xFF00, so the host binds hid-generic (raw access through hidraw) and
// no input driver interprets the data. Item encoding: HID 1.11, section 6.2.2.
#include <array>
#include <cstdint>

namespace vio::drivers {

inline constexpr std::array<std::uint8_t, 107> kHidImuReportDescriptor{
    0x06, 0x00, 0xFF,              // Usage Page (Vendor Defined 0xFF00)
    0x09, 0x01,                    // Usage (0x01: vio IMU)
    0xA1, 0x01,                    // Collection (Application)
    0x85, 0x01,                    //   Report ID (1): one sample
    0x09, 0x10,                    //   Usage (0x10: sample counter)
    0x15, 0x00,                    //   Logical Minimum (0)
    0x27, 0xFF, 0xFF, 0x00, 0x00,  //   Logical Maximum (65535)
    0x75, 0x10,                    //   Report Size (16)
    0x95, 0x01,                    //   Report Count (1)
    0x81, 0x02,                    //   Input (Data, Variable, Absolute)
    0x09, 0x11,                    //   Usage (0x11: device time, us; wraps through all 32 bits,
    0x27, 0xFF, 0xFF, 0xFF, 0x7F,  //   Logical Maximum (2^31 - 1): item data are signed)
    0x75, 0x20,                    //   Report Size (32)
    0x81, 0x02,                    //   Input
    0x19, 0x20,                    //   Usage Minimum (0x20: gyro x; 0x21 y, 0x22 z,
    0x29, 0x25,                    //   Usage Maximum (0x25)       0x23..0x25 accel x y z)
    0x16, 0x00, 0x80,              //   Logical Minimum (-32768)
    0x26, 0xFF, 0x7F,              //   Logical Maximum (32767)
    0x75, 0x10,                    //   Report Size (16)
    0x95, 0x06,                    //   Report Count (6)
    0x81, 0x02,                    //   Input
    0x09, 0x26,                    //   Usage (0x26: temperature, 0.01 degC)
    0x95, 0x01,                    //   Report Count (1)
    0x81, 0x02,                    //   Input
    0x09, 0x27,                    //   Usage (0x27: flags)
    0x15, 0x00,                    //   Logical Minimum (0)
    0x26, 0xFF, 0x00,              //   Logical Maximum (255)
    0x75, 0x08,                    //   Report Size (8)
    0x81, 0x02,                    //   Input
    0x85, 0x02,                    //   Report ID (2): scales, GET_REPORT(Feature)
    0x09, 0x30,                    //   Usage (0x30: format version)
    0x09, 0x31,                    //   Usage (0x31: reserved)
    0x95, 0x02,                    //   Report Count (2)
    0xB1, 0x02,                    //   Feature (Data, Variable, Absolute)
    0x09, 0x32,                    //   Usage (0x32: output data rate, Hz)
    0x27, 0xFF, 0xFF, 0x00, 0x00,  //   Logical Maximum (65535)
    0x75, 0x10,                    //   Report Size (16)
    0x95, 0x01,                    //   Report Count (1)
    0xB1, 0x02,                    //   Feature
    0x09, 0x33,                    //   Usage (0x33: gyro scale, nrad/s per LSB)
    0x09, 0x34,                    //   Usage (0x34: accel scale, nm/s^2 per LSB)
    0x27, 0xFF, 0xFF, 0xFF, 0x7F,  //   Logical Maximum (2^31 - 1)
    0x75, 0x20,                    //   Report Size (32)
    0x95, 0x02,                    //   Report Count (2)
    0xB1, 0x02,                    //   Feature
    0xC0,                          // End Collection
};

}  // namespace vio::drivers
