// Fuzz target: the HID IMU report codec and HidImuStream. The input is a sequence of records
// [u8 length][u16 host-time step, 10 us units][length bytes of report]; each report goes through
// the stream in batches of up to 8, as HidImu::read does. Whatever the bytes, nothing may crash,
// decoded reports must re-encode to the same bytes, and stamped samples must have strictly
// increasing t_ns and finite values.
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <span>

#include "vio/drivers/hid_imu/hid_imu_report.hpp"
#include "vio/drivers/hid_imu/hid_imu_stream.hpp"

namespace {

using namespace vio::drivers;

void check(bool ok) {
  if (!ok) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::span<const std::uint8_t> all(data, size);
  HidImuRawSample raw;
  if (decode_hid_imu_sample(all, raw) == HidImuDecode::ok) {
    const auto again = encode_hid_imu_sample(raw);
    check(std::memcmp(again.data(), data, again.size()) == 0);
  }
  HidImuDeviceConfig cfg;
  if (decode_hid_imu_config(all, cfg) == HidImuDecode::ok) {
    check(cfg.odr_hz > 0 && cfg.gyro_scale_nrad_s > 0 && cfg.accel_scale_nm_s2 > 0);
    const auto again = encode_hid_imu_config(cfg);
    check(std::memcmp(again.data() + 3, data + 3, again.size() - 3) == 0);  // byte 2 is reserved
  }

  HidImuStream stream({});
  stream.set_device_config({1, 200, 1064225, 4788403});
  std::array<vio::hal::ImuSample, 8> batch{};
  std::size_t pushed = 0;
  bool have_last = false;
  std::int64_t last_t = 0;
  auto flush = [&] {
    const std::size_t kept = stream.stamp(std::span(batch.data(), pushed));
    for (std::size_t k = 0; k < kept; ++k) {
      check(!have_last || batch[k].t_ns > last_t);
      have_last = true;
      last_t = batch[k].t_ns;
      for (std::size_t a = 0; a < 3; ++a) check(std::isfinite(batch[k].gyro_rps[a]) && std::isfinite(batch[k].accel_mps2[a]));
    }
    pushed = 0;
  };
  std::int64_t host_ns = 1'000'000'000;
  std::size_t i = 0;
  std::uint64_t reports = 0;
  while (i + 3 <= size) {
    const std::size_t len = data[i];
    host_ns += static_cast<std::int64_t>(data[i + 1] | (data[i + 2] << 8)) * 10'000;
    i += 3;
    const std::size_t n = len < size - i ? len : size - i;
    const std::span<const std::uint8_t> report(data + i, n);
    i += n;
    ++reports;
    if (pushed > 0 && stream.starts_new_baseline(report, host_ns)) flush();
    if (stream.push(report, host_ns, batch[pushed]) == vio::hal::IoStatus::ok && ++pushed == batch.size()) flush();
  }
  flush();
  const HidImuStreamStats& s = stream.stats();
  check(s.samples + s.rejected + s.other_reports <= reports);
  return 0;
}
