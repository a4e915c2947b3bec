// ICM-42688 FIFO packet codec (packet structure 3, DS-000347 6.1) and time-stamp unwrap.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>

#include "vio/drivers/spi_imu/icm42688_fifo.hpp"

namespace {

using namespace vio::drivers;
namespace ir = vio::drivers::icm42688;

constexpr std::uint8_t kHeader3 = ir::FIFO_HEADER_ACCEL | ir::FIFO_HEADER_GYRO | ir::FIFO_HEADER_TMST_ODR;

TEST(Icm42688Fifo, DecodesBigEndianPacket3) {
  // Bytes as the datasheet lays them out: header, AX AY AZ, GX GY GZ (high byte first), T, TS.
  const std::array<std::uint8_t, 16> b{0x68, 0x00, 0x10, 0xFF, 0xF0, 0x08, 0x00,
                                       0x12, 0x34, 0x80, 0x01, 0x00, 0x00, 0xF6, 0xAB, 0xCD};
  Icm42688RawPacket p;
  ASSERT_EQ(decode_icm42688_packet(b, p), Icm42688Packet::ok);
  EXPECT_EQ(p.header, 0x68);
  EXPECT_EQ(p.accel[0], 16);
  EXPECT_EQ(p.accel[1], -16);
  EXPECT_EQ(p.accel[2], 2048);
  EXPECT_EQ(p.gyro[0], 0x1234);
  EXPECT_EQ(p.gyro[1], -32767);
  EXPECT_EQ(p.gyro[2], 0);
  EXPECT_EQ(p.temperature, -10);
  EXPECT_EQ(p.timestamp_us, 0xABCD);
}

TEST(Icm42688Fifo, EncodeIsTheInverse) {
  Icm42688RawPacket p;
  p.header = kHeader3 | ir::FIFO_HEADER_ODR_GYRO;  // ODR-changed bits are allowed
  p.accel = {-1, 32767, -32767};
  p.gyro = {1, -2, 3};
  p.temperature = 127;
  p.timestamp_us = 65535;
  Icm42688RawPacket q;
  ASSERT_EQ(decode_icm42688_packet(encode_icm42688_packet(p), q), Icm42688Packet::ok);
  EXPECT_EQ(q.accel, p.accel);
  EXPECT_EQ(q.gyro, p.gyro);
  EXPECT_EQ(q.temperature, p.temperature);
  EXPECT_EQ(q.timestamp_us, p.timestamp_us);
}

TEST(Icm42688Fifo, EmptyFifoReadsAsHeaderMsg) {
  std::array<std::uint8_t, 16> b{};
  b.fill(0xFF);
  Icm42688RawPacket p;
  EXPECT_EQ(decode_icm42688_packet(b, p), Icm42688Packet::empty);
  b[0] = 0x80;
  EXPECT_EQ(decode_icm42688_packet(b, p), Icm42688Packet::empty);
}

TEST(Icm42688Fifo, RejectsOtherPacketStructures) {
  Icm42688RawPacket p;
  auto with_header = [](std::uint8_t h) {
    std::array<std::uint8_t, 16> b{};
    b[0] = h;
    return b;
  };
  EXPECT_EQ(decode_icm42688_packet(with_header(0x48), p), Icm42688Packet::bad_header);  // packet 1: accel only
  EXPECT_EQ(decode_icm42688_packet(with_header(0x28), p), Icm42688Packet::bad_header);  // packet 2: gyro only
  EXPECT_EQ(decode_icm42688_packet(with_header(0x78), p), Icm42688Packet::bad_header);  // packet 4: 20-bit
  EXPECT_EQ(decode_icm42688_packet(with_header(0x60), p), Icm42688Packet::bad_header);  // no ODR time stamp
  EXPECT_EQ(decode_icm42688_packet(with_header(0x6C), p), Icm42688Packet::bad_header);  // FSYNC time stamp
  EXPECT_EQ(decode_icm42688_packet(with_header(0x00), p), Icm42688Packet::bad_header);
  const auto ok = with_header(kHeader3);
  EXPECT_EQ(decode_icm42688_packet(std::span(ok.data(), 15), p), Icm42688Packet::truncated);
  EXPECT_EQ(decode_icm42688_packet(std::span<const std::uint8_t>(), p), Icm42688Packet::truncated);
}

TEST(Icm42688Fifo, InvalidMarkerIsReportedWithItsTimestamp) {
  Icm42688RawPacket p;
  p.header = kHeader3;
  p.gyro = {0, ir::kInvalidSample, 0};
  p.timestamp_us = 1234;
  Icm42688RawPacket q;
  EXPECT_EQ(decode_icm42688_packet(encode_icm42688_packet(p), q), Icm42688Packet::invalid_data);
  EXPECT_EQ(q.timestamp_us, 1234);
  p.gyro = {0, 0, 0};
  p.accel = {ir::kInvalidSample, 0, 0};
  EXPECT_EQ(decode_icm42688_packet(encode_icm42688_packet(p), q), Icm42688Packet::invalid_data);
}

TEST(Icm42688Fifo, UnwrapFollowsConsecutivePacketsAcrossTheWrap) {
  // 200 Hz: 5000 us apart; 65536 is not a multiple, so the stamps wrap at varying phases.
  std::int64_t t = 60'000;
  std::int64_t truth = 60'000;
  for (int k = 0; k < 1000; ++k) {
    truth += 5000;
    const auto stamp = static_cast<std::uint16_t>(truth & 0xFFFF);
    t = unwrap_icm42688_stamp(stamp, t + 5000, t);
    ASSERT_EQ(t, truth) << "packet " << k;
  }
}

TEST(Icm42688Fifo, UnwrapResolvesManyWrapsFromAHint) {
  // 1.7 s without packets (26 wraps): a host-clock prediction 20 ms off still picks the right one.
  const std::int64_t last = 1'000'000;
  const std::int64_t truth = last + 1'700'123;
  const auto stamp = static_cast<std::uint16_t>(truth & 0xFFFF);
  EXPECT_EQ(unwrap_icm42688_stamp(stamp, truth + 20'000, last), truth);
  EXPECT_EQ(unwrap_icm42688_stamp(stamp, truth - 20'000, last), truth);
  // A prediction off by more than half a wrap lands on a neighbouring wrap: that is the limit.
  EXPECT_EQ(unwrap_icm42688_stamp(stamp, truth + 40'000, last), truth + 65'536);
}

TEST(Icm42688Fifo, UnwrapNeverGoesBack) {
  // A hint behind the previous packet (a bad prediction) still yields a later time.
  const std::int64_t last = 500'000;
  const std::int64_t t = unwrap_icm42688_stamp(static_cast<std::uint16_t>(last & 0xFFFF), 0, last);
  EXPECT_GT(t, last);
  EXPECT_EQ((t - last) % 65'536, 0);
  EXPECT_EQ(t - last, 65'536);
}

}  // namespace
