// Fuzz target: the ICM-42688 FIFO packet codec and the driver's read path. The input is first
// decoded as packets (16 bytes each: decoded packets must re-encode to the same bytes), then fed
// to an Icm42688 on a scripted chip as records [u8 length][u8 pause, 0.1 ms units][length bytes]:
// the bytes are injected into the chip's FIFO between its own packets before a read of up to 8
// samples after the pause. Whatever the bytes: nothing crashes, every read returns at most the
// span, t_ns and seq strictly increase across reads, values are finite.
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <span>

#include "../spi_imu_fake_chip.hpp"
#include "vio/drivers/spi_imu/icm42688.hpp"
#include "vio/drivers/spi_imu/icm42688_fifo.hpp"

namespace {

using namespace vio::drivers;

void check(bool ok) {
  if (!ok) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  for (std::size_t i = 0; i + 16 <= size; i += 16) {
    Icm42688RawPacket p;
    const auto bytes = std::span<const std::uint8_t>(data + i, 16);
    const Icm42688Packet kind = decode_icm42688_packet(bytes, p);
    if (kind == Icm42688Packet::ok || kind == Icm42688Packet::invalid_data) {
      const auto again = encode_icm42688_packet(p);
      check(std::memcmp(again.data(), bytes.data(), 16) == 0);
    }
    const std::int64_t last = static_cast<std::int64_t>(p.timestamp_us) * 7;
    const std::int64_t t = unwrap_icm42688_stamp(p.timestamp_us, last + static_cast<std::int64_t>(data[i]) * 1000 - 100'000, last);
    check(t > last && ((t - p.timestamp_us) & 0xFFFF) == 0);
  }

  FakeClock clock(1'000'000'000);
  test::FakeIcm42688Chip chip(clock);
  Icm42688Config config;
  config.rest_check_samples = 0;
  Icm42688 imu(config, std::make_unique<test::FakeSpiLink>(chip), nullptr, &clock);
  check(imu.start() == vio::hal::IoStatus::ok);
  std::array<vio::hal::ImuSample, 8> out{};
  bool have = false;
  std::int64_t last_t = 0;
  std::uint64_t last_seq = 0;
  std::size_t i = 0;
  while (i + 2 <= size) {
    const std::size_t len = data[i];
    clock.advance_ns(static_cast<std::int64_t>(data[i + 1]) * 100'000);
    i += 2;
    const std::size_t n = len < size - i ? len : size - i;
    chip.inject_fifo_bytes(std::span<const std::uint8_t>(data + i, n));
    i += n;
    std::size_t got = 0;
    const vio::hal::IoStatus st = imu.read(out, got, 2'000'000);
    check(st == vio::hal::IoStatus::ok ? got >= 1 && got <= out.size() : got == 0);
    for (std::size_t k = 0; k < got; ++k) {
      check(!have || (out[k].t_ns > last_t && out[k].seq > last_seq));
      have = true;
      last_t = out[k].t_ns;
      last_seq = out[k].seq;
      for (std::size_t a = 0; a < 3; ++a) check(std::isfinite(out[k].gyro_rps[a]) && std::isfinite(out[k].accel_mps2[a]));
    }
  }
  return 0;
}
