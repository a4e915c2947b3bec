// The DBC and the codec agree: vio.dbc is parsed here (a small parser of the BO_/SG_/BA_ lines
// we use, independent of vio_can.h) and every frame PoseCanEncoder produces is decoded generically
// from the DBC's start bit, length, sign, factor and offset, then compared with the input pose
// within half a DBC step. A layout mismatch (start, length, sign, scale, identifier, DLC) fails.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <cstdint>
#include <fstream>
#include <map>
#include <numbers>
#include <random>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "vio/firmware/can_inbound.hpp"
#include "vio/firmware/pose_can_encoder.hpp"
#include "vio_can.h"

namespace {

using vio::firmware::CanPose;
using vio::firmware::PoseCanConfig;
using vio::firmware::PoseCanEncoder;

struct DbcSignal {
  std::string name;
  unsigned start = 0;
  unsigned len = 0;
  bool intel = true;
  bool is_signed = false;
  double factor = 1.0;
  double offset = 0.0;
  double min = 0.0;
  double max = 0.0;
  std::string unit;
};

struct DbcMessage {
  std::uint32_t id = 0;
  std::string name;
  unsigned dlc = 0;
  std::string sender;
  std::vector<DbcSignal> signals;
  int frame_format = 0;  // BA_ "VFrameFormat": 0 standard, 14 standard FD
  int brs = 0;           // BA_ "CANFD_BRS"
  int cycle_ms = 0;      // BA_ "GenMsgCycleTime"

  const DbcSignal* signal(const std::string& n) const {
    for (const auto& s : signals) {
      if (s.name == n) return &s;
    }
    return nullptr;
  }
};

struct Dbc {
  std::map<std::uint32_t, DbcMessage> messages;
  std::vector<std::string> nodes;
  std::map<std::string, std::map<long, std::string>> value_tables;  // "id/signal" -> value -> name
};

// Hand-written (no std::regex: GCC 12 reports a -Wmaybe-uninitialized false positive inside
// <regex> under ASan, which -Werror turns into a build failure).
Dbc parse_dbc(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  Dbc dbc;
  DbcMessage* current = nullptr;
  std::string line;
  int line_no = 0;
  auto fail = [&](const std::string& what) {
    throw std::runtime_error(path + ":" + std::to_string(line_no) + ": " + what + ": " + line);
  };
  while (std::getline(in, line)) {
    ++line_no;
    char name[64] = {};
    char sender[64] = {};
    if (line.rfind("BO_ ", 0) == 0) {
      unsigned id = 0;
      unsigned dlc = 0;
      if (std::sscanf(line.c_str(), "BO_ %u %63[^:]: %u %63s", &id, name, &dlc, sender) != 4) fail("unparsed BO_");
      DbcMessage msg;
      msg.id = id;
      msg.name = name;
      msg.dlc = dlc;
      msg.sender = sender;
      current = &(dbc.messages[msg.id] = msg);
    } else if (line.rfind(" SG_ ", 0) == 0) {
      if (current == nullptr) fail("SG_ outside BO_");
      DbcSignal sig;
      unsigned start = 0;
      unsigned len = 0;
      char order = 0;
      char sign = 0;
      char unit[32] = {};
      int consumed = 0;
      const int n = std::sscanf(line.c_str(), " SG_ %63s : %u|%u@%c%c (%lf,%lf) [%lf|%lf] %n", name, &start, &len,
                                &order, &sign, &sig.factor, &sig.offset, &sig.min, &sig.max, &consumed);
      if (n != 9 || consumed == 0) fail("unparsed SG_");
      const std::string rest = line.substr(static_cast<std::size_t>(consumed));
      const std::size_t close = rest.find('"', 1);
      if (rest.empty() || rest[0] != '"' || close == std::string::npos || close > sizeof unit) fail("SG_ unit");
      sig.unit = rest.substr(1, close - 1);
      if (rest.find_first_not_of(' ', close + 1) == std::string::npos) fail("SG_ without receivers");
      if ((order != '0' && order != '1') || (sign != '+' && sign != '-')) fail("SG_ byte order / sign");
      sig.name = name;
      sig.start = start;
      sig.len = len;
      sig.intel = order == '1';
      sig.is_signed = sign == '-';
      current->signals.push_back(sig);
    } else if (line.rfind("BA_ \"", 0) == 0) {
      char attr[64] = {};
      unsigned id = 0;
      int v = 0;
      if (std::sscanf(line.c_str(), "BA_ \"%63[^\"]\" BO_ %u %d;", attr, &id, &v) == 3) {
        auto& msg = dbc.messages.at(id);
        const std::string a = attr;
        if (a == "VFrameFormat") msg.frame_format = v;
        if (a == "CANFD_BRS") msg.brs = v;
        if (a == "GenMsgCycleTime") msg.cycle_ms = v;
      }
    } else if (line.rfind("BU_:", 0) == 0) {
      std::istringstream names(line.substr(4));
      for (std::string nm; names >> nm;) dbc.nodes.push_back(nm);
    } else if (line.rfind("VAL_ ", 0) == 0) {
      unsigned id = 0;
      int consumed = 0;
      if (std::sscanf(line.c_str(), "VAL_ %u %63s %n", &id, name, &consumed) != 2) fail("unparsed VAL_");
      auto& table = dbc.value_tables[std::to_string(id) + "/" + name];
      std::istringstream rest(line.substr(static_cast<std::size_t>(consumed)));
      long value = 0;
      while (rest >> value) {
        std::string text;
        rest >> std::ws;
        if (rest.get() != '"' || !std::getline(rest, text, '"')) fail("VAL_ pair");
        table[value] = text;
      }
    } else if (line.empty()) {
      current = nullptr;
    }
  }
  return dbc;
}

// Generic Intel-order decode from the DBC alone (no vio_can.h): little-endian bit numbering.
double raw_of(const DbcSignal& s, const std::uint8_t* data, bool& invalid) {
  std::uint64_t bits = 0;
  for (unsigned i = 0; i < s.len; ++i) {
    const unsigned b = s.start + i;
    if ((data[b / 8] >> (b % 8)) & 1U) bits |= std::uint64_t{1} << i;
  }
  if (s.is_signed) {  // our signed signals are at most 32 bits
    const std::int64_t sign = std::int64_t{1} << (s.len - 1);
    const std::int64_t v = static_cast<std::int64_t>(bits) - ((static_cast<std::int64_t>(bits) & sign) != 0 ? 2 * sign : 0);
    invalid = v == -sign;
    return static_cast<double>(v);
  }
  // Unsigned physical quantities (scaled: the sigmas) use all ones as invalid; counters, flags,
  // enumerations and time stamps have no invalid pattern.
  invalid = s.factor != 1.0 && s.len < 64 && bits == (std::uint64_t{1} << s.len) - 1;
  return static_cast<double>(bits);
}

std::string dbc_path() { return std::string(VIO_CAN_DBC_PATH); }

constexpr double rad_to_deg = 180.0 / std::numbers::pi;

// The physical value each signal must decode to for `pose` (NaN: must be the invalid pattern).
std::map<std::string, double> expected_signals(const CanPose& p, std::uint8_t seq, bool fd) {
  std::array<double, 4> q = p.q_w_i;
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  for (double& c : q) c = c / n * (p.q_w_i[3] < 0.0 ? -1.0 : 1.0);
  const auto t_us = static_cast<double>(p.t_ns / 1000);
  std::map<std::string, double> e{
      {"Seq", seq},
      {"TimestampUs", fd ? t_us : static_cast<double>((p.t_ns / 1000) % (std::int64_t{1} << 40))},
      {"Status", static_cast<double>(p.status)},
      {"ImuOnly", p.imu_only ? 1.0 : 0.0},
      {"ResetCounter", p.reset_counter},
      {"Saturated", 0.0},
      {"PositionX", p.p_w_i[0]},
      {"PositionY", p.p_w_i[1]},
      {"PositionZ", p.p_w_i[2]},
      {"PositionSigma", p.position_sigma_m},
      {"YawSigma", p.yaw_sigma_rad * rad_to_deg},
      {"RollPitchSigma", p.roll_pitch_sigma_rad * rad_to_deg},
      {"TrackedFeatures", p.tracked_features},
      {"Inliers", p.inliers},
      {"QuatX", q[0]},
      {"QuatY", q[1]},
      {"QuatZ", q[2]},
      {"QuatW", q[3]},
      {"VelX", p.v_w_mps[0]},
      {"VelY", p.v_w_mps[1]},
      {"VelZ", p.v_w_mps[2]},
      {"RateX", p.omega_i_rps[0]},
      {"RateY", p.omega_i_rps[1]},
      {"RateZ", p.omega_i_rps[2]},
  };
  return e;
}

CanPose random_pose(std::mt19937_64& rng, std::int64_t t_ns) {
  std::uniform_real_distribution<double> pos(-5000.0, 5000.0);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_real_distribution<double> vel(-30.0, 30.0);
  std::uniform_real_distribution<double> sig(0.0, 60.0);
  std::uniform_int_distribution<int> count(0, 255);
  CanPose p;
  p.t_ns = t_ns;
  p.p_w_i = {pos(rng), pos(rng), pos(rng)};
  p.q_w_i = {unit(rng), unit(rng), unit(rng), unit(rng)};
  p.v_w_mps = {vel(rng), vel(rng), vel(rng)};
  p.omega_i_rps = {vel(rng), vel(rng), vel(rng)};
  p.position_sigma_m = sig(rng);
  p.yaw_sigma_rad = sig(rng) / rad_to_deg;
  p.roll_pitch_sigma_rad = sig(rng) / rad_to_deg;
  p.status = static_cast<vio::firmware::VioStatus>(count(rng) % 4);
  p.imu_only = count(rng) % 2 == 1;
  p.reset_counter = static_cast<std::uint8_t>(count(rng));
  p.tracked_features = static_cast<std::uint32_t>(count(rng));
  p.inliers = static_cast<std::uint32_t>(count(rng));
  return p;
}

TEST(CanDbc, DeclaresEveryMessageOfTheProtocol) {
  const Dbc dbc = parse_dbc(dbc_path());
  const std::map<std::uint32_t, std::pair<std::string, unsigned>> want{
      {0x300, {"VIO_State", 8}},        {0x301, {"VIO_PositionX", 8}}, {0x302, {"VIO_PositionY", 8}},
      {0x303, {"VIO_PositionZ", 8}},    {0x304, {"VIO_Orientation", 8}}, {0x305, {"VIO_Velocity", 8}},
      {0x306, {"VIO_AngularRate", 8}},  {0x310, {"VIO_PoseFD", 64}},   {0x320, {"VIO_Command", 8}},
      {0x321, {"VIO_CommandAck", 8}},   {0x322, {"VIO_WheelSpeed", 8}}};
  ASSERT_EQ(dbc.messages.size(), want.size());
  for (const auto& [id, name_dlc] : want) {
    ASSERT_TRUE(dbc.messages.count(id)) << "no BO_ " << id;
    const DbcMessage& m = dbc.messages.at(id);
    EXPECT_EQ(m.name, name_dlc.first);
    EXPECT_EQ(m.dlc, name_dlc.second) << m.name;
    EXPECT_EQ(m.frame_format, id == 0x310 ? 14 : 0) << m.name;
    EXPECT_EQ(m.brs, id == 0x310 ? 1 : 0) << m.name;
    for (const auto& s : m.signals) {
      EXPECT_TRUE(s.intel) << m.name << "." << s.name;
      EXPECT_LE(s.start + s.len, 8 * m.dlc) << m.name << "." << s.name;
      EXPECT_EQ(s.offset, 0.0) << m.name << "." << s.name;
      // [min|max] is the valid raw range (invalid pattern excluded) times the factor.
      if (s.is_signed) {
        const double max_raw = std::ldexp(1.0, static_cast<int>(s.len) - 1) - 1.0;
        EXPECT_NEAR(s.max, max_raw * s.factor, 1e-9 * std::abs(s.max) + 1e-12) << m.name << "." << s.name;
        if (s.name != "QuatW") {
          EXPECT_NEAR(s.min, -max_raw * s.factor, 1e-9 * std::abs(s.min) + 1e-12) << s.name;
        }
      }
    }
    // No two signals of a message overlap.
    std::vector<int> owner(8 * m.dlc, -1);
    for (std::size_t k = 0; k < m.signals.size(); ++k) {
      for (unsigned b = m.signals[k].start; b < m.signals[k].start + m.signals[k].len; ++b) {
        EXPECT_EQ(owner[b], -1) << m.name << ": bit " << b << " in " << m.signals[k].name;
        owner[b] = static_cast<int>(k);
      }
    }
  }
  EXPECT_EQ(dbc.messages.at(0x300).cycle_ms, 5);
  EXPECT_EQ(dbc.messages.at(0x305).cycle_ms, 20);
  EXPECT_EQ(dbc.value_tables.at("768/Status").at(2), "inertial_only");
  EXPECT_EQ(dbc.value_tables.at("800/Command").at(1), "reset");
  EXPECT_EQ(dbc.value_tables.at("800/Command").at(2), "set_origin");
  EXPECT_NE(std::find(dbc.nodes.begin(), dbc.nodes.end(), "VIO"), dbc.nodes.end());
}

// Every signal of every frame the encoder sends, decoded from the DBC, equals the input.
void check_epochs(std::uint32_t base, bool fd, bool classic) {
  const Dbc dbc = parse_dbc(dbc_path());
  PoseCanConfig cfg;
  cfg.base_id = base;
  cfg.classic_divider = classic ? decltype(cfg.classic_divider){1, 1, 1, 1, 1, 1, 1}
                                : decltype(cfg.classic_divider){0, 0, 0, 0, 0, 0, 0};
  cfg.fd_divider = fd ? 1 : 0;
  PoseCanEncoder enc(cfg);
  std::mt19937_64 rng(42);
  std::map<std::string, int> checked;
  for (int epoch = 0; epoch < 300; ++epoch) {
    const std::uint8_t seq = enc.next_seq();
    // Times past the 40-bit wrap too.
    const std::int64_t t_ns = (epoch % 2 == 0 ? std::int64_t{1} << 50 : 0) + std::int64_t{5'000'000} * epoch + 123'456;
    const CanPose pose = random_pose(rng, t_ns);
    std::array<vio::hal::CanFrame, PoseCanEncoder::max_frames_per_epoch> frames;
    const std::size_t n = enc.encode(pose, frames);
    ASSERT_EQ(n, (classic ? 7U : 0U) + (fd ? 1U : 0U));
    for (std::size_t k = 0; k < n; ++k) {
      const auto& f = frames[k];
      const std::uint32_t dbc_id = f.id - base + VIO_CAN_BASE_ID_DEFAULT;
      ASSERT_TRUE(dbc.messages.count(dbc_id)) << "frame id " << f.id << " not in the DBC";
      const DbcMessage& m = dbc.messages.at(dbc_id);
      EXPECT_EQ(f.len, m.dlc) << m.name;
      EXPECT_EQ(f.fd, m.frame_format == 14) << m.name;
      EXPECT_EQ(f.brs, m.brs == 1) << m.name;
      EXPECT_FALSE(f.extended);
      const auto want = expected_signals(pose, seq, f.fd);
      for (const auto& s : m.signals) {
        ASSERT_TRUE(want.count(s.name)) << m.name << "." << s.name << " has no expected value in this test";
        bool invalid = false;
        const double phys = raw_of(s, f.data.data(), invalid) * s.factor + s.offset;
        const double w = want.at(s.name);
        if (std::isnan(w)) {
          EXPECT_TRUE(invalid) << m.name << "." << s.name;
          continue;
        }
        EXPECT_FALSE(invalid) << m.name << "." << s.name;
        // Half a step, plus double rounding of the 64-bit time stamp.
        EXPECT_NEAR(phys, w, 0.5 * s.factor * (1.0 + 1e-9) + std::abs(w) * 1e-15) << m.name << "." << s.name
                                                                                 << " epoch " << epoch;
        ++checked[m.name + "." + s.name];
      }
    }
  }
  std::size_t expected_signal_count = 0;
  for (const auto& [id, m] : dbc.messages) {
    if ((id == 0x310 && fd) || (id < 0x310 && classic)) expected_signal_count += m.signals.size();
  }
  EXPECT_EQ(checked.size(), expected_signal_count) << "every signal of every sent message was checked";
}

TEST(CanDbc, ClassicFramesDecodeFromTheDbcToTheInput) { check_epochs(0x300, false, true); }
TEST(CanDbc, FdFrameDecodesFromTheDbcToTheInput) { check_epochs(0x300, true, false); }
TEST(CanDbc, AnotherBaseShiftsEveryIdentifier) { check_epochs(0x123, true, true); }

TEST(CanDbc, InvalidAndSaturatedValuesUseTheDbcPatterns) {
  const Dbc dbc = parse_dbc(dbc_path());
  PoseCanEncoder enc(PoseCanConfig{});
  CanPose p;
  p.p_w_i = {std::nan(""), 1e12, -1e12};
  p.v_w_mps = {40.0, -40.0, std::nan("")};
  p.position_sigma_m = -1.0;  // not a sigma: invalid
  p.tracked_features = 1000;
  std::array<vio::hal::CanFrame, PoseCanEncoder::max_frames_per_epoch> frames;
  ASSERT_EQ(enc.encode(p, frames), 7U);  // epoch 0: the pose group and the 1/4-rate frames
  auto value = [&](std::uint32_t id, const char* sig, bool& invalid) {
    for (const auto& f : frames) {
      if (f.id == id) return raw_of(*dbc.messages.at(id).signal(sig), f.data.data(), invalid);
    }
    ADD_FAILURE() << "no frame " << id;
    return 0.0;
  };
  bool invalid = false;
  value(0x301, "PositionX", invalid);
  EXPECT_TRUE(invalid);
  EXPECT_EQ(value(0x302, "PositionY", invalid), 2147483647.0);
  EXPECT_FALSE(invalid);
  EXPECT_EQ(value(0x303, "PositionZ", invalid), -2147483647.0);
  EXPECT_FALSE(invalid);
  value(0x301, "PositionSigma", invalid);
  EXPECT_TRUE(invalid);
  EXPECT_EQ(value(0x301, "TrackedFeatures", invalid), 255.0);
  EXPECT_EQ(value(0x300, "Saturated", invalid), 1.0);
  EXPECT_EQ(enc.saturated_epochs(), 1U);
}

TEST(CanDbc, InboundFramesMatchTheDbc) {
  const Dbc dbc = parse_dbc(dbc_path());
  std::uint8_t data[8];
  const vio_can_wheel_speed w{-1.234, 0.5678, 200};
  ASSERT_EQ(vio_can_wheel_speed_encode(&w, data), 0U);
  const DbcMessage& wm = dbc.messages.at(0x322);
  bool invalid = false;
  EXPECT_NEAR(raw_of(*wm.signal("Speed"), data, invalid) * wm.signal("Speed")->factor, -1.234, 0.0005);
  EXPECT_NEAR(raw_of(*wm.signal("YawRate"), data, invalid) * wm.signal("YawRate")->factor, 0.5678, 0.00005);
  EXPECT_EQ(raw_of(*wm.signal("Counter"), data, invalid), 200.0);

  const vio_can_command c{VIO_CAN_COMMAND_SET_ORIGIN, 77};
  vio_can_command_encode(&c, data);
  const DbcMessage& cm = dbc.messages.at(0x320);
  EXPECT_EQ(raw_of(*cm.signal("Command"), data, invalid), 2.0);
  EXPECT_EQ(raw_of(*cm.signal("Token"), data, invalid), 77.0);
  EXPECT_EQ(dbc.value_tables.at("800/Command").at(2), "set_origin");

  const auto ack = vio::firmware::make_command_ack(0x300, 2, 77, VIO_CAN_RESULT_REJECTED);
  const DbcMessage& am = dbc.messages.at(0x321);
  EXPECT_EQ(ack.id, am.id);
  EXPECT_EQ(ack.len, am.dlc);
  EXPECT_EQ(raw_of(*am.signal("Command"), ack.data.data(), invalid), 2.0);
  EXPECT_EQ(raw_of(*am.signal("Token"), ack.data.data(), invalid), 77.0);
  EXPECT_EQ(raw_of(*am.signal("Result"), ack.data.data(), invalid), 2.0);
  EXPECT_EQ(dbc.value_tables.at("801/Result").at(2), "rejected");
}

}  // namespace
