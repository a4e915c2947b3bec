// vio-firmware --can-in end to end (issue 5): a vio-sim corridor replayed at --speed max with a
// candump log of commands and wheel speeds received, the pose going into --can-log and the
// trajectory. A set origin before any state is rejected; a reset at ~8 s restarts the estimator
// (ResetCounter +1, the output continuous, poses at IMU rate throughout); a set origin at ~14 s makes
// that pose the origin (ResetCounter +1, the trajectory continues smoothly from 0); an unknown and a
// malformed command are answered so; the counts are in the statistics. A broken --can-in log exits 3
// naming the file and line.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "child_process.hpp"
#include "vio/firmware/candump_log_reader.hpp"
#include "vio/tools/sim/simulator.hpp"
#include "vio_can.h"

namespace vio::firmware {
namespace {
namespace fs = std::filesystem;
using vio::test::json_number;
using vio::test::read_file;

constexpr std::int64_t kS = 1'000'000'000;
constexpr std::uint32_t kBase = 0x300;

struct TumPose {
  std::int64_t t_ns = 0;
  Eigen::Vector3d p;
  Eigen::Quaterniond q;
};

std::vector<TumPose> read_tum(const fs::path& path) {
  std::vector<TumPose> out;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) {
    long long s = 0, ns = 0;
    double x, y, z, qx, qy, qz, qw;
    if (std::sscanf(line.c_str(), "%lld.%lld %lf %lf %lf %lf %lf %lf %lf", &s, &ns, &x, &y, &z, &qx, &qy, &qz, &qw) != 9) continue;
    out.push_back(TumPose{s * kS + ns, Eigen::Vector3d(x, y, z), Eigen::Quaterniond(qw, qx, qy, qz)});
  }
  return out;
}

// state_groundtruth_estimate0/data.csv: t, p x y z, q w x y z, ...
std::vector<TumPose> read_groundtruth(const fs::path& path) {
  std::vector<TumPose> out;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    long long t = 0;
    double x, y, z, qw, qx, qy, qz;
    if (std::sscanf(line.c_str(), "%lld,%lf,%lf,%lf,%lf,%lf,%lf,%lf", &t, &x, &y, &z, &qw, &qx, &qy, &qz) != 8) continue;
    out.push_back(TumPose{t, Eigen::Vector3d(x, y, z), Eigen::Quaterniond(qw, qx, qy, qz)});
  }
  return out;
}
// The row at or just after t_ns (the last one past the end).
const TumPose& at_time(const std::vector<TumPose>& v, std::int64_t t_ns) {
  const auto it = std::lower_bound(v.begin(), v.end(), t_ns, [](const TumPose& p, std::int64_t t) { return p.t_ns < t; });
  return it == v.end() ? v.back() : *it;
}

// Heading of the robot's forward axis (body z) on the ground.
double heading_of(const Eigen::Quaterniond& q) {
  const Eigen::Vector3d f = q * Eigen::Vector3d::UnitZ();
  return std::atan2(f.y(), f.x());
}

std::string candump_line(std::int64_t t_ns, std::uint32_t id, const std::vector<std::uint8_t>& data) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%lld.%09lld) can0 %03X#", static_cast<long long>(t_ns / kS),
                static_cast<long long>(t_ns % kS), id);
  std::string s = buf;
  for (std::uint8_t b : data) {
    std::snprintf(buf, sizeof buf, "%02X", b);
    s += buf;
  }
  return s + "\n";
}

class CanCommandReplay : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dataset_ = new fs::path(fs::path(::testing::TempDir()) /
                            ("vio_can_cmd_replay_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed())));
    fs::remove_all(*dataset_);
    tools::SimulationConfig c = tools::default_simulation_config();
    c.profile = "corridor";
    c.duration_s = 20.0;
    c.seed = 7;
    for (core::CameraCalibration& cam : c.cameras) cam = tools::downscaled_camera(cam, 2);
    tools::Simulator sim(c);
    tools::EurocDatasetSink sink(*dataset_, c);
    (void)sim.run(sink);
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dataset_);
    delete dataset_;
  }
  // The first IMU stamp of the dataset: the commands are placed relative to it.
  static std::int64_t first_imu_ns() {
    std::ifstream in(*dataset_ / "mav0" / "imu0" / "data.csv");
    for (std::string line; std::getline(in, line);) {
      if (!line.empty() && line[0] != '#') return std::stoll(line.substr(0, line.find(',')));
    }
    return -1;
  }
  static fs::path* dataset_;
};
fs::path* CanCommandReplay::dataset_ = nullptr;

bool skip(std::string& why) {
#ifdef VIO_CROSSCOMPILING
  why = "cross build: the firmware binary is for the target";
  return true;
#else
  (void)why;
  return false;
#endif
}

TEST_F(CanCommandReplay, ResetAndSetOriginFromCanReachThePoseAndAreAcknowledged) {
  std::string why;
  if (skip(why)) GTEST_SKIP() << why;
  vio::test::ScratchDir dir("vio_can_cmd_replay");
  const std::int64_t t0 = first_imu_ns();
  ASSERT_GT(t0, 0);
  const std::int64_t t_early = t0 + 10'000'000;  // before any state: rejected
  const std::int64_t t_reset = t0 + 8 * kS + 2'500'000;  // between two IMU samples
  const std::int64_t t_origin = t0 + 14 * kS + 2'500'000;
  const std::int64_t t_unknown = t0 + 15 * kS;
  const std::int64_t t_malformed = t0 + 16 * kS;
  std::string log;
  log += candump_line(t_early, kBase + 0x20, {VIO_CAN_COMMAND_SET_ORIGIN, 0x44});
  // Wheel speeds at 10 Hz from 1 s, one frame missing (counter 40 never sent) and one too short.
  int wheel_sent = 0;
  for (int k = 0; k < 180; ++k) {
    if (k == 40) continue;
    const std::int64_t t = t0 + kS + k * 100'000'000LL;
    if (t_reset < t && log.find("#0111") == std::string::npos) {
      log += candump_line(t_reset, kBase + 0x20, {VIO_CAN_COMMAND_RESET, 0x11});
    }
    if (t_origin < t && log.find("#0222") == std::string::npos) {
      log += candump_line(t_origin, kBase + 0x20, {VIO_CAN_COMMAND_SET_ORIGIN, 0x22});
    }
    if (t_unknown <= t && log.find("#0733") == std::string::npos) {
      log += candump_line(t_unknown, kBase + 0x20, {0x07, 0x33});
    }
    if (t_malformed <= t && log.find(" can0 320#02\n") == std::string::npos) {
      log += candump_line(t_malformed - 1000, kBase + 0x22, {0x01, 0x02});          // DLC 2 < 5
      log += candump_line(t_malformed, kBase + 0x20, {VIO_CAN_COMMAND_SET_ORIGIN});  // DLC 1
    }
    const vio_can_wheel_speed w{1.0, 0.01, static_cast<std::uint8_t>(k)};
    std::vector<std::uint8_t> d(8);
    (void)vio_can_wheel_speed_encode(&w, d.data());
    log += candump_line(t, kBase + 0x22, d);
    ++wheel_sent;
  }
  std::ofstream(dir / "cmds.log") << log;
  std::ofstream(dir / "cfg.yaml") << "sensors: {camera: {driver: replay}, imu: {driver: replay}}\n"
                                     "can: {wheel_speed: true}\n"
                                     // vio-sim's robots drive along body z (body x up): the heading a
                                     // set origin zeroes is that axis's.
                                     "estimator: {smoother: {non_holonomic: {forward_axis: [0, 0, 1], up_axis: [1, 0, 0]}}}\n";

  const fs::path out = dir / "out.log", tum = dir / "t.tum", stats = dir / "s.json";
  vio::test::SpawnOptions so;
  so.stderr_file = dir / "err.txt";
  const pid_t pid = vio::test::spawn(VIO_FIRMWARE_BIN,
                                     {"--replay", dataset_->string(), "--config", (dir / "cfg.yaml").string(), "--speed",
                                      "max", "--can-in", (dir / "cmds.log").string(), "--can-log", out.string(),
                                      "--trajectory-out", tum.string(), "--stats-out", stats.string(), "--quiet"},
                                     so);
  ASSERT_GT(pid, 0);
  ASSERT_EQ(vio::test::wait_exit(pid, 600'000), 0) << read_file(dir / "err.txt");

  // --- the CAN output: acks and the ResetCounter -------------------------------------------------
  const CandumpLog can = read_candump_log(out.string());
  struct State {
    std::int64_t t_ns;
    std::uint8_t reset_counter;
    std::uint8_t status;
    std::size_t index;
  };
  struct AckAt {
    vio_can_command_ack ack;
    std::size_t index;
  };
  std::vector<State> states;
  std::vector<AckAt> acks;
  for (std::size_t k = 0; k < can.frames.size(); ++k) {
    const hal::CanFrame& f = can.frames[k];
    if (f.id == kBase + VIO_CAN_OFFSET_STATE) {
      vio_can_state s{};
      vio_can_state_decode(f.data.data(), &s);
      // TimestampUs is the sensor time mod 2^40 us; the dataset's stamps are below that.
      states.push_back(State{static_cast<std::int64_t>(s.timestamp_us) * 1000, s.reset_counter, s.status, k});
    } else if (f.id == kBase + VIO_CAN_OFFSET_COMMAND_ACK) {
      vio_can_command_ack a{};
      vio_can_command_ack_decode(f.data.data(), &a);
      acks.push_back(AckAt{a, k});
    }
  }
  ASSERT_EQ(acks.size(), 5U);
  const std::uint8_t want[5][3] = {{VIO_CAN_COMMAND_SET_ORIGIN, 0x44, VIO_CAN_RESULT_REJECTED},
                                   {VIO_CAN_COMMAND_RESET, 0x11, VIO_CAN_RESULT_ACCEPTED},
                                   {VIO_CAN_COMMAND_SET_ORIGIN, 0x22, VIO_CAN_RESULT_ACCEPTED},
                                   {0x07, 0x33, VIO_CAN_RESULT_UNKNOWN_COMMAND},
                                   {VIO_CAN_COMMAND_SET_ORIGIN, 0x00, VIO_CAN_RESULT_MALFORMED}};
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(acks[i].ack.command, want[i][0]) << "ack " << i;
    EXPECT_EQ(acks[i].ack.token, want[i][1]) << "ack " << i;
    EXPECT_EQ(acks[i].ack.result, want[i][2]) << "ack " << i;
  }
  // Each ack goes out just before the first epoch sampled after the command's stamp (the same epoch
  // every run: --speed max is deterministic).
  const std::int64_t t_cmd[5] = {t_early, t_reset, t_origin, t_unknown, t_malformed};
  auto first_state_after = [&](std::int64_t t) {
    // TimestampUs truncates to us: compare at that resolution.
    return std::find_if(states.begin(), states.end(), [&](const State& s) { return s.t_ns > t - t % 1000 + 999; });
  };
  for (std::size_t i = 0; i < 5; ++i) {
    const auto it = first_state_after(t_cmd[i]);
    ASSERT_NE(it, states.end());
    ASSERT_NE(it, states.begin());
    EXPECT_GT(acks[i].index, (it - 1)->index) << "ack " << i << " before the epoch it belongs after";
    EXPECT_LT(acks[i].index, it->index) << "ack " << i << " later than the first epoch after the command";
  }
  // ResetCounter: +1 at the reset epoch (the estimator acts at its next sample: within a few epochs)
  // and exactly +1 at the set-origin epoch.
  const auto at_reset = first_state_after(t_reset);
  const std::uint8_t before_reset = (at_reset - 1)->reset_counter;
  const auto changed = std::find_if(at_reset, states.end(), [&](const State& s) { return s.reset_counter != before_reset; });
  ASSERT_NE(changed, states.end());
  // The estimator acts at its first sample after the stamp; the publisher shows it once it reads
  // that state, which at --speed max may be some epochs later (the publisher runs ahead of the
  // estimator).
  std::printf("reset at %.3f s: ResetCounter changed at %.3f s\n", static_cast<double>(t_reset - t0) * 1e-9,
              static_cast<double>(changed->t_ns - t0) * 1e-9);
  EXPECT_LT(changed->t_ns - t_reset, 2 * kS) << "the reset was not acted on";
  EXPECT_EQ(changed->reset_counter, static_cast<std::uint8_t>(before_reset + 1));
  EXPECT_EQ(changed->status, VIO_CAN_STATUS_INITIALISING) << "re-initialising after a reset";
  const auto at_origin = first_state_after(t_origin);
  EXPECT_EQ(at_origin->reset_counter, static_cast<std::uint8_t>((at_origin - 1)->reset_counter + 1));
  std::printf("ResetCounter %u before the reset, %u after it, %u after the set origin; at the end %u\n", before_reset,
              changed->reset_counter, at_origin->reset_counter, states.back().reset_counter);

  // --- the trajectory: at IMU rate throughout, 0 at the set origin, smooth ----------------------
  const std::vector<TumPose> poses = read_tum(tum);
  const std::vector<TumPose>& poses_as_gt = poses;
  ASSERT_GT(poses.size(), 3000U);
  std::int64_t max_gap_ns = 0;
  for (std::size_t k = 1; k < poses.size(); ++k) max_gap_ns = std::max(max_gap_ns, poses[k].t_ns - poses[k - 1].t_ns);
  EXPECT_LE(max_gap_ns, 5'100'000) << "a pose missing (the IMU is 200 Hz)";
  EXPECT_EQ(static_cast<double>(poses.size()), json_number(read_file(stats), "poses_out"));
  const auto origin = std::find_if(poses.begin(), poses.end(), [&](const TumPose& p) { return p.t_ns > t_origin; });
  ASSERT_NE(origin, poses.end());
  ASSERT_NE(origin, poses.begin());
  EXPECT_LT(origin->p.norm(), 1e-5) << "the pose at the set origin is the origin";
  EXPECT_LT(std::abs(heading_of(origin->q)), 1e-5) << "the robot drives along the new x axis";
  EXPECT_GT(std::abs(heading_of((origin - 1)->q)), 0.1) << "the heading before was not already 0";
  EXPECT_GT((origin - 1)->p.norm(), 1.0) << "the pose before the set origin was away from the origin";
  // Smooth: steps per epoch like those before the commands, across the reset and the set origin
  // (the step at the set origin itself is the frame change).
  auto max_step = [&](std::int64_t from, std::int64_t to) {
    double m = 0.0;
    for (std::size_t k = 1; k < poses.size(); ++k) {
      if (poses[k].t_ns <= from || poses[k].t_ns > to) continue;
      if (poses[k].t_ns > t_origin && poses[k - 1].t_ns <= t_origin) continue;
      m = std::max(m, (poses[k].p - poses[k - 1].p).norm());
    }
    return m;
  };
  const double step_before = max_step(t0 + 3 * kS, t0 + 7 * kS);
  const double step_reset = max_step(t_reset - kS, t_reset + 5 * kS);
  const double step_origin = max_step(t_origin, t_origin + 2 * kS);
  std::printf("largest position step per epoch: %.4f m (3..7 s), %.4f m (around the reset), %.4f m (after the set "
              "origin)\n", step_before, step_reset, step_origin);
  // Around the reset the output is continuous: the new start is placed where dead reckoning has got
  // to and turned onto its attitude, so no jump to the origin (the robot is metres from it). With the
  // new start's heading taken from the Euler yaw of body x (vertical here) the first solves moved the
  // output 7-10 cm in one epoch; turned by the twist of the relative rotation, 5.3-5.5 mm, as in
  // steady driving (8.4-8.8 mm).
  EXPECT_LT(step_reset, 2.0 * step_before) << "the output jumped at the reset";
  EXPECT_GT((at_time(poses_as_gt, t_reset).p).norm(), 2.0) << "the robot must be away from the origin for this check";
  EXPECT_LT(step_origin, 0.05);
  // After the set origin the pose moves on from 0 as the robot does: its distance from the origin at
  // the end matches the ground truth's displacement over the same interval (a yaw rotation of the
  // frame keeps distances).
  const std::vector<TumPose> gt = read_groundtruth(*dataset_ / "mav0" / "state_groundtruth_estimate0" / "data.csv");
  const TumPose& last = poses.back();
  const Eigen::Vector3d gt_move = at_time(gt, last.t_ns).p - at_time(gt, origin->t_ns).p;
  std::printf("after the set origin: %.3f m from it at the end, ground truth moved %.3f m\n", last.p.norm(),
              gt_move.norm());
  EXPECT_GT(gt_move.norm(), 1.0) << "the dataset must move after the set origin for this check";
  EXPECT_NEAR(last.p.norm(), gt_move.norm(), 0.1 + 0.2 * gt_move.norm());

  // --- the statistics ----------------------------------------------------------------------------
  const std::string json = read_file(stats);
  auto in_object = [&](const std::string& object, const std::string& key) {
    const std::size_t at = json.find("\"" + object + "\": {");
    if (at == std::string::npos) return -1.0;
    return json_number(json.substr(at, json.find('}', at) - at), key);
  };
  EXPECT_EQ(in_object("can_commands", "received"), 5.0) << json;
  EXPECT_EQ(in_object("can_commands", "accepted"), 2.0);
  EXPECT_EQ(in_object("can_commands", "rejected"), 1.0);
  EXPECT_EQ(in_object("can_commands", "unknown"), 1.0);
  EXPECT_EQ(in_object("can_commands", "malformed"), 1.0);
  EXPECT_EQ(in_object("can_commands", "acks_sent"), 5.0);
  EXPECT_EQ(in_object("wheel_speed", "received"), static_cast<double>(wheel_sent));
  EXPECT_EQ(in_object("wheel_speed", "lost"), 1.0);
  EXPECT_EQ(in_object("wheel_speed", "malformed"), 1.0);
  EXPECT_GE(json_number(json, "reset_count"), 1.0);
  EXPECT_EQ(json_number(json, "imu_dropped"), 0.0);
  EXPECT_EQ(json_number(json, "epochs_out"), json_number(json, "imu_in"));
}

TEST_F(CanCommandReplay, BadCanInLogExitsThreeNamingFileAndLine) {
  std::string why;
  if (skip(why)) GTEST_SKIP() << why;
  vio::test::ScratchDir dir("vio_can_cmd_replay");
  std::ofstream(dir / "bad.log") << "(1.000000) can0 320#0105\n(1.5) can0 320#01X5\n";
  vio::test::SpawnOptions so;
  so.stderr_file = dir / "err.txt";
  const pid_t pid = vio::test::spawn(VIO_FIRMWARE_BIN,
                                     {"--replay", dataset_->string(), "--speed", "max", "--can-in",
                                      (dir / "bad.log").string(), "--can-log", (dir / "out.log").string(), "--quiet"},
                                     so);
  ASSERT_GT(pid, 0);
  EXPECT_EQ(vio::test::wait_exit(pid, 60'000), 3);
  const std::string err = read_file(dir / "err.txt");
  EXPECT_NE(err.find("--can-in: " + (dir / "bad.log").string() + ":2: data '01X5'"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(dir / "out.log")) << "nothing is created before the inputs are read";
  // --can-in without --replay is a usage error.
  const pid_t pid2 = vio::test::spawn(VIO_FIRMWARE_BIN, {"--config", "x.yaml", "--can-in", "bad.log"}, so);
  ASSERT_GT(pid2, 0);
  EXPECT_EQ(vio::test::wait_exit(pid2, 60'000), 2);
}

}  // namespace
}  // namespace vio::firmware
