// Fuzz target: the ADIS16448 burst codec and the driver's read path. The input is first decoded
// as 28-byte frames with and 26-byte frames without the CRC (frames that decode ok must re-encode
// to the same bytes), then fed to an Adis16448 on a scripted chip with data-ready edges as records
// [u8 pause, 0.1 ms units][28 bytes]: the bytes replace the chip's next burst answer. Whatever the
// bytes: nothing crashes, every read returns at most one sample, t_ns and seq strictly increase,
// values are finite.
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <span>

#include "../adis16448_fake_chip.hpp"
#include "vio/drivers/spi_imu/adis16448.hpp"
#include "vio/drivers/spi_imu/adis16448_burst.hpp"

namespace {

using namespace vio::drivers;

void check(bool ok) {
  if (!ok) std::abort();
}

void roundtrip(std::span<const std::uint8_t> bytes, bool crc) {
  Adis16448RawFrame f;
  if (decode_adis16448_burst(bytes, crc, f) != Adis16448Frame::ok) return;
  std::array<std::uint8_t, adis16448::kBurstBytesMax> again{};
  encode_adis16448_burst(f, crc, again);
  check(std::memcmp(again.data() + 2, bytes.data() + 2, adis16448_burst_bytes(crc) - 2) == 0);
  check(std::isfinite(adis16448_temperature_c(f.temp)));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  for (std::size_t i = 0; i + 28 <= size; i += 28) roundtrip(std::span<const std::uint8_t>(data + i, 28), true);
  for (std::size_t i = 0; i + 26 <= size; i += 26) roundtrip(std::span<const std::uint8_t>(data + i, 26), false);

  FakeClock clock(1'000'000'000);
  test::FakeAdis16448Chip chip(clock);
  Adis16448Config config;
  config.rest_check_samples = 0;
  config.self_test = (size % 2) == 0;
  auto edges = std::make_unique<FakeGpioEdges>(clock, 1 << 14);
  chip.edges = edges.get();
  Adis16448 imu(config, std::make_unique<test::FakeAdis16448Link>(chip), std::move(edges), &clock);
  check(imu.start() == vio::hal::IoStatus::ok);
  chip.script_edges_until(clock.now_ns() + 10'000'000'000);
  std::array<vio::hal::ImuSample, 2> out{};
  bool have = false;
  std::int64_t last_t = 0;
  std::uint64_t last_seq = 0;
  for (std::size_t i = 0; i + 1 <= size; i += 29) {
    clock.advance_ns(static_cast<std::int64_t>(data[i]) * 100'000);
    const std::size_t n = size - i - 1 < 28 ? size - i - 1 : 28;
    chip.inject_burst(std::span<const std::uint8_t>(data + i + 1, n));
    std::size_t got = 0;
    (void)imu.read(out, got, 20'000'000);
    check(got <= 1);
    for (std::size_t k = 0; k < got; ++k) {
      const auto& s = out[k];
      check(!have || (s.t_ns > last_t && s.seq > last_seq));
      for (int a = 0; a < 3; ++a) {
        check(std::isfinite(s.gyro_rps[static_cast<std::size_t>(a)]) &&
              std::isfinite(s.accel_mps2[static_cast<std::size_t>(a)]));
      }
      have = true;
      last_t = s.t_ns;
      last_seq = s.seq;
    }
  }
  return 0;
}
