// PoseCanEncoder (rates, sequence counter, saturation), CandumpLogWriter (the exact candump -l
// text), CandumpLogBus (ring + writer thread), decode_inbound, largest_sigma_3x3, and that the
// per-frame paths allocate nothing.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <unistd.h>

#include "vio/firmware/can_inbound.hpp"
#include "vio/firmware/candump_log_bus.hpp"
#include "vio/firmware/candump_log_writer.hpp"
#include "vio/firmware/pose_can_encoder.hpp"
#include "vio/hal/clock.hpp"
#include "vio/rt/alloc_guard.hpp"
#include "vio_can.h"

namespace {

using namespace vio::firmware;
using vio::hal::CanFrame;
using Frames = std::array<CanFrame, PoseCanEncoder::max_frames_per_epoch>;

std::filesystem::path temp_file(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("vio_can_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir / name;
}

std::vector<std::string> read_lines(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

class ManualClock final : public vio::hal::Clock {
 public:
  std::int64_t now_ns() const override { return t_.load(); }
  void sleep_until_ns(std::int64_t t_ns) override {
    if (t_ns > t_.load()) t_.store(t_ns);
  }
  std::atomic<std::int64_t> t_{0};
};

TEST(PoseCanEncoder, DefaultRatesAndOneSeqPerEpoch) {
  PoseCanEncoder enc(PoseCanConfig{});
  CanPose p;
  Frames f;
  for (int e = 0; e < 520; ++e) {
    p.t_ns = 1'000'000'000LL + 5'000'000LL * e;
    const std::size_t n = enc.encode(p, f);
    const bool slow = e % 4 == 0;
    ASSERT_EQ(n, slow ? 7U : 5U) << "epoch " << e;
    for (std::size_t k = 0; k < n; ++k) {
      EXPECT_EQ(f[k].data[0], static_cast<std::uint8_t>(e)) << "Seq of frame " << k << " epoch " << e;
      EXPECT_EQ(f[k].len, 8U);
      EXPECT_FALSE(f[k].fd);
      EXPECT_TRUE(vio::hal::is_valid_can_frame(f[k]));
    }
    EXPECT_EQ(f[0].id, 0x300U);  // State first
    for (std::size_t k = 1; k < n; ++k) EXPECT_GT(f[k].id, f[k - 1].id);
  }
  EXPECT_EQ(enc.epochs(), 520U);
  EXPECT_EQ(enc.next_seq(), static_cast<std::uint8_t>(520));  // wrapped past 255
  EXPECT_EQ(enc.saturated_epochs(), 0U);
}

TEST(PoseCanEncoder, FdOnlyAndMixedConfigurations) {
  PoseCanConfig cfg;
  cfg.classic_divider = {0, 0, 0, 0, 0, 0, 0};
  cfg.fd_divider = 1;
  PoseCanEncoder fd_only(cfg);
  Frames f;
  CanPose p;
  ASSERT_EQ(fd_only.encode(p, f), 1U);
  EXPECT_EQ(f[0].id, 0x310U);
  EXPECT_TRUE(f[0].fd && f[0].brs);
  EXPECT_EQ(f[0].len, 64U);

  cfg.classic_divider = {2, 2, 2, 2, 2, 4, 0};
  cfg.fd_divider = 0;
  PoseCanEncoder half(cfg);
  EXPECT_EQ(half.encode(p, f), 6U);  // epoch 0: pose group + velocity
  EXPECT_EQ(half.encode(p, f), 0U);  // epoch 1: nothing, Seq still advances
  ASSERT_EQ(half.encode(p, f), 5U);
  EXPECT_EQ(f[0].data[0], 2U);
}

TEST(PoseCanEncoder, RejectsConfigurationsThatCannotWork) {
  PoseCanConfig bad_base;
  bad_base.base_id = 0x7F0;
  EXPECT_THROW(PoseCanEncoder{bad_base}, std::invalid_argument);
  PoseCanConfig no_state;
  no_state.classic_divider = {0, 1, 1, 1, 1, 0, 0};
  EXPECT_THROW(PoseCanEncoder{no_state}, std::invalid_argument);
  PoseCanConfig odd;
  odd.classic_divider = {2, 3, 2, 2, 2, 4, 4};
  try {
    PoseCanEncoder enc(odd);
    FAIL() << "divider 3 with State at 2 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("classic_divider[1]"), std::string::npos) << e.what();
  }
}

TEST(PoseCanEncoder, SaturationSetsTheStateFlagAndNegativeTimeClampsToZero) {
  PoseCanEncoder enc(PoseCanConfig{});
  Frames f;
  CanPose p;
  p.t_ns = -5;
  ASSERT_EQ(enc.encode(p, f), 7U);
  vio_can_state s{};
  vio_can_state_decode(f[0].data.data(), &s);
  EXPECT_TRUE(s.saturated);
  EXPECT_EQ(s.timestamp_us, 0U);

  p.t_ns = 10'000;
  ASSERT_EQ(enc.encode(p, f), 5U);
  vio_can_state_decode(f[0].data.data(), &s);
  EXPECT_FALSE(s.saturated);
  EXPECT_EQ(s.timestamp_us, 10U);

  p.v_w_mps = {100.0, 0.0, 0.0};  // velocity not sent this epoch: no effect on the flag
  enc.encode(p, f);
  vio_can_state_decode(f[0].data.data(), &s);
  EXPECT_FALSE(s.saturated);
  enc.encode(p, f);
  ASSERT_EQ(enc.encode(p, f), 7U);  // epoch 4: sent, clamped
  vio_can_state_decode(f[0].data.data(), &s);
  EXPECT_TRUE(s.saturated);
  vio_can_velocity v{};
  vio_can_velocity_decode(f[5].data.data(), &v);
  EXPECT_DOUBLE_EQ(v.vel_x_mps, 32.767);
  EXPECT_EQ(enc.saturated_epochs(), 2U);
}

TEST(CandumpLogWriter, FormatsLikeCandumpDashL) {
  std::array<char, CandumpLogWriter::max_line_len> buf{};
  CanFrame f;
  f.id = 0x301;
  f.len = 8;
  for (std::uint8_t k = 0; k < 8; ++k) f.data[k] = static_cast<std::uint8_t>(0x11 * k);
  std::size_t n = CandumpLogWriter::format_line(f, 1436509052249713123LL, "vcan0", buf);
  EXPECT_EQ(std::string(buf.data(), n), "(1436509052.249713) vcan0 301#0011223344556677");

  f.id = 0x1F;
  f.len = 2;
  n = CandumpLogWriter::format_line(f, 5'000'123'999LL, "can1", buf);
  EXPECT_EQ(std::string(buf.data(), n), "(0000000005.000123) can1 01F#0011");

  f.extended = true;
  f.id = 0x12345;
  f.len = 0;
  n = CandumpLogWriter::format_line(f, 0, "vcan0", buf);
  EXPECT_EQ(std::string(buf.data(), n), "(0000000000.000000) vcan0 00012345#");

  CanFrame fd;
  fd.id = 0x310;
  fd.fd = true;
  fd.brs = true;
  fd.len = 12;
  fd.data[0] = 0xAB;
  fd.data[11] = 0xCD;
  n = CandumpLogWriter::format_line(fd, 1'000'000'000LL, "vcan0", buf);
  EXPECT_EQ(std::string(buf.data(), n), "(0000000001.000000) vcan0 310##1AB00000000000000000000CD");
  fd.brs = false;
  n = CandumpLogWriter::format_line(fd, 1'000'000'000LL, "vcan0", buf);
  EXPECT_EQ(std::string(buf.data(), n).substr(26, 6), "310##0");

  CanFrame bad;
  bad.len = 9;  // classic frames carry at most 8 bytes
  EXPECT_EQ(CandumpLogWriter::format_line(bad, 0, "vcan0", buf), 0U);
}

TEST(CandumpLogWriter, BadPathsAndNamesAreClearErrors) {
  try {
    CandumpLogWriter w("/nonexistent-dir/x.log");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-dir/x.log"), std::string::npos) << e.what();
  }
  EXPECT_THROW(CandumpLogWriter(temp_file("a.log").string(), "has space"), std::invalid_argument);
  EXPECT_THROW(CandumpLogWriter(temp_file("a.log").string(), ""), std::invalid_argument);
}

TEST(CanRealTime, EncodeWriteAndSendAllocateNothing) {
  ASSERT_TRUE(vio::rt::alloc_guard::replacement_active());
  PoseCanConfig cfg;
  cfg.fd_divider = 2;
  PoseCanEncoder enc(cfg);
  const auto path = temp_file("alloc.log");
  CandumpLogWriter writer(path.string());
  ManualClock clock;
  const auto bus_path = temp_file("alloc_bus.log");
  CandumpLogBus bus(bus_path.string(), clock);
  Frames f;
  CanPose p;
  p.q_w_i = {0.1, 0.2, 0.3, -0.9};
  std::size_t frames = 0;
  {
    vio::rt::AllocGuard guard;
    for (int e = 0; e < 200; ++e) {
      p.t_ns = 5'000'000LL * e;
      const std::size_t n = enc.encode(p, f);
      for (std::size_t k = 0; k < n; ++k) {
        ASSERT_TRUE(writer.write(f[k], p.t_ns));
        ASSERT_EQ(bus.send(f[k]), vio::hal::IoStatus::ok);
        ++frames;
      }
      // Keep the ring (1024 frames) from filling up faster than the writer thread drains it.
      if (e % 50 == 49) {
        ASSERT_TRUE(bus.flush());
      }
    }
    EXPECT_EQ(guard.allocations(), 0U);
  }
  EXPECT_GT(frames, 1000U);
  ASSERT_TRUE(writer.flush());
  ASSERT_TRUE(bus.flush());
  EXPECT_EQ(read_lines(path).size(), frames);
  EXPECT_EQ(read_lines(bus_path).size(), frames);
  EXPECT_EQ(bus.stats().tx_frames, frames);
}

TEST(CandumpLogBus, WritesSentFramesStampedByItsClock) {
  ManualClock clock;
  const auto path = temp_file("bus.log");
  {
    CandumpLogBus bus(path.string(), clock, "can0");
    CanFrame f;
    f.id = 0x300;
    f.len = 8;
    f.data[0] = 0x2A;
    clock.t_.store(7'000'001'000LL);
    EXPECT_EQ(bus.send(f), vio::hal::IoStatus::ok);
    CanFrame bad;
    bad.id = 0x800;  // beyond 11 bits
    EXPECT_EQ(bus.send(bad), vio::hal::IoStatus::bad_data);
    CanFrame in;
    EXPECT_EQ(bus.receive(in, 1'000'000), vio::hal::IoStatus::timeout);
    EXPECT_EQ(clock.now_ns(), 7'001'001'000LL);  // the timeout was waited on the bus clock
    EXPECT_EQ(bus.error_state(), vio::hal::CanErrorState::active);
    EXPECT_EQ(bus.stats().bad_frames, 1U);
  }  // destructor drains and closes
  const auto lines = read_lines(path);
  ASSERT_EQ(lines.size(), 1U);
  EXPECT_EQ(lines[0], "(0000000007.000001) can0 300#2A00000000000000");
}

TEST(CanInbound, CommandsWheelSpeedAndMalformedFrames) {
  InboundMessage m;
  CanFrame f;
  f.id = 0x320;
  f.len = 2;
  f.data[0] = VIO_CAN_COMMAND_RESET;
  f.data[1] = 9;
  ASSERT_EQ(decode_inbound(f, 0x300, m), InboundResult::ok);
  EXPECT_EQ(m.kind, InboundKind::command);
  EXPECT_EQ(m.command.command, VIO_CAN_COMMAND_RESET);
  EXPECT_EQ(m.command.token, 9U);

  f.len = 1;
  EXPECT_EQ(decode_inbound(f, 0x300, m), InboundResult::malformed);
  EXPECT_EQ(m.command.token, 0U);  // a byte the frame does not carry reads as 0
  f.len = 8;
  f.fd = true;
  EXPECT_EQ(decode_inbound(f, 0x300, m), InboundResult::malformed);
  f.fd = false;
  f.extended = true;
  EXPECT_EQ(decode_inbound(f, 0x300, m), InboundResult::not_ours);
  f.extended = false;
  EXPECT_EQ(decode_inbound(f, 0x200, m), InboundResult::not_ours);

  CanFrame w;
  w.id = 0x322;
  w.len = 5;
  const vio_can_wheel_speed ws{1.5, -0.25, 3};
  std::uint8_t d[8];
  vio_can_wheel_speed_encode(&ws, d);
  for (int k = 0; k < 8; ++k) w.data[static_cast<std::size_t>(k)] = d[k];
  ASSERT_EQ(decode_inbound(w, 0x300, m), InboundResult::ok);
  EXPECT_EQ(m.kind, InboundKind::wheel_speed);
  EXPECT_DOUBLE_EQ(m.wheel_speed.speed_mps, 1.5);
  EXPECT_DOUBLE_EQ(m.wheel_speed.yaw_rate_rps, -0.25);
  EXPECT_EQ(m.wheel_speed.counter, 3U);
  w.len = 4;
  EXPECT_EQ(decode_inbound(w, 0x300, m), InboundResult::malformed);

  const CanFrame ack = make_command_ack(0x300, 1, 9, VIO_CAN_RESULT_ACCEPTED);
  EXPECT_EQ(ack.id, 0x321U);
  EXPECT_EQ(ack.data[0], 1U);
  EXPECT_EQ(ack.data[1], 9U);
  EXPECT_EQ(ack.data[2], 0U);
}

TEST(LargestSigma, MatchesKnownEigenvalues) {
  EXPECT_DOUBLE_EQ(largest_sigma_3x3({4, 0, 0, 0, 1, 0, 0, 0, 9}), 3.0);
  // [[2,1,0],[1,2,0],[0,0,1]]: eigenvalues 3, 1, 1.
  EXPECT_NEAR(largest_sigma_3x3({2, 1, 0, 1, 2, 0, 0, 0, 1}), std::sqrt(3.0), 1e-12);
  // [[2,-1,0],[-1,2,-1],[0,-1,2]]: eigenvalues 2 - sqrt2, 2, 2 + sqrt2.
  EXPECT_NEAR(largest_sigma_3x3({2, -1, 0, -1, 2, -1, 0, -1, 2}), std::sqrt(2.0 + std::sqrt(2.0)), 1e-12);
  // Rank one v v^T with v = (1, 2, 2): eigenvalue |v|^2 = 9.
  EXPECT_NEAR(largest_sigma_3x3({1, 2, 2, 2, 4, 4, 2, 4, 4}), 3.0, 1e-12);
  EXPECT_TRUE(std::isnan(largest_sigma_3x3({-1, 0, 0, 0, -2, 0, 0, 0, -3})));
  EXPECT_TRUE(std::isnan(largest_sigma_3x3({1, 0, 0, 0, std::nan(""), 0, 0, 0, 1})));
}

}  // namespace
