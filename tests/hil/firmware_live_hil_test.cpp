// vio-firmware live, on real kernel drivers only, in the qemu guest (tests/hil/run-guest.sh with
// vivid, uhid + hid-generic, vcan0, and the vio-firmware binary as a --tool): the camera is vivid's
// capture node (V4l2Camera, GREY 320x180 at 10 fps from vivid's test pattern), the IMU a virtual USB
// HID IMU this test creates on /dev/uhid (virtual_hid_imu.hpp, 200 Hz, HidImu through hidraw), the
// pose goes out on vcan0 (SocketCanBus), watched by can-utils' candump.
//   1. live: started with NOTIFY_SOCKET on a socket of this test, it says READY=1; after ~5 s SIGTERM
//      stops it with exit 0, its statistics show IMU samples and frames in, and candump saw the CAN
//      pose frames (VIO_State at 0x300 ... ) it counted as sent;
//   2. --record DIR --duration 4: the recording (EuRoC layout) holds the virtual IMU's values and
//      vivid's frames, and vio-firmware --replay DIR replays every recorded sample and frame;
//   3. the system clock (CLOCK_REALTIME) stepped +1 h and then -2 h while it runs: nothing notices,
//      the VIO_State stamps on the bus keep increasing one IMU period apart.
// Under TCG emulation timings only show that things run, not real-time behaviour: the threads run
// SCHED_OTHER here (an emulated estimator at SCHED_FIFO would starve the test's own IMU emitter).
#include <gtest/gtest.h>
#include <signal.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "child_process.hpp"
#include "vio/drivers/replay/euroc_dataset.hpp"
#include "vio_can.h"
#include "vio/rt/clock.hpp"
#include "virtual_hid_imu.hpp"

namespace vio::drivers {
namespace {

namespace fs = std::filesystem;
using namespace vio::drivers::hil;  // VirtualImu, kScales, kMs

constexpr const char* kFirmware = "/usr/bin/vio-firmware";
constexpr const char* kCandump = "/usr/bin/candump";
constexpr const char* kVideo = "/dev/video0";

using vio::test::json_number;
using vio::test::read_file;
using vio::test::wait_exit;

// The board configuration of the guest: vivid, the virtual IMU (by VID:PID:serial), vcan0, and a
// calibration of the 320x180 image inline.
std::string live_config() {
  return std::string(
      "sensors:\n"
      "  camera: {driver: v4l2, device: /dev/video0, width: 320, height: 180, rate_hz: 10, pixel_format: grey8,\n"
      "           buffers: 4, auto_exposure: true}\n"
      "  imu: {driver: hid, device: \"1209:a1b0:VIO-HIL-1\", rate_hz: 200}\n"
      "calibration:\n"
      "  camchain:\n"
      "    cam0:\n"
      "      camera_model: pinhole\n"
      "      intrinsics: [300.0, 300.0, 160.0, 90.0]\n"
      "      distortion_model: radtan\n"
      "      distortion_coeffs: [0.0, 0.0, 0.0, 0.0]\n"
      "      resolution: [320, 180]\n"
      "      T_cam_imu:\n"
      "        - [0.0, -1.0, 0.0, 0.0]\n"
      "        - [0.0, 0.0, -1.0, 0.0]\n"
      "        - [1.0, 0.0, 0.0, -0.05]\n"
      "        - [0.0, 0.0, 0.0, 1.0]\n"
      "      timeshift_cam_imu: 0.0\n"
      "  imu: {accelerometer_noise_density: 2.0e-3, accelerometer_random_walk: 3.0e-3,\n"
      "        gyroscope_noise_density: 1.6968e-4, gyroscope_random_walk: 1.9393e-5, update_rate: 200.0}\n"
      "threads:\n"
      "  imu: {priority: 0}\n"
      "  camera: {priority: 0}\n"
      "  frontend: {priority: 0}\n"
      "  estimator: {priority: 0}\n"
      "  publisher: {priority: 0}\n"
      "can: {enabled: true, interface: vcan0, base_id: 0x300, pose_rate_hz: 200, twist_rate_hz: 50}\n");
}

// vio-firmware with args and extra environment; stdout and stderr to out_file.
pid_t spawn(const std::vector<std::string>& args, const std::vector<std::string>& env_extra, const fs::path& out_file) {
  vio::test::SpawnOptions o;
  o.extra_env = env_extra;
  o.stdout_file = out_file;
  return vio::test::spawn(kFirmware, args, o);
}

int sh(const std::string& cmd) {
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

class FirmwareLiveHil : public ::testing::Test {
 protected:
  void SetUp() override {
    if (geteuid() != 0 || !fs::exists("/dev/uhid") || access(kVideo, F_OK) != 0 || access(kFirmware, X_OK) != 0 ||
        access(kCandump, X_OK) != 0) {
      GTEST_SKIP() << "needs root, /dev/uhid, vivid's /dev/video0, vio-firmware and candump: run through "
                      "tests/hil/run-guest.sh (tests/hil/CMakeLists.txt, hil.firmware_live)";
    }
    std::ofstream(dir_ / "live.yaml") << live_config();
  }
  fs::path dir_ = "/tmp";
};

TEST_F(FirmwareLiveHil, RunsOnVividUhidAndVcanUntilSigterm) {
  VirtualImu imu;
  ASSERT_TRUE(imu.ok());
  ASSERT_FALSE(VirtualImu::hidraw_path().empty()) << "no hidraw node for the uhid device";
  imu.start_emitting();
  // candump -L: "(t) vcan0 300#..." per frame; started before the firmware.
  ASSERT_EQ(sh(std::string(kCandump) + " -L vcan0 > /tmp/live-candump.log 2>&1 & echo $! > /tmp/candump.pid"), 0);
  rt::sleep_for_ns(300 * kMs);

  vio::test::NotifySocket notify("live_hil");
  ASSERT_TRUE(notify.bound());
  const fs::path out = dir_ / "live-out.txt";
  const fs::path stats = dir_ / "live-stats.json";
  const std::int64_t t_spawn = rt::monotonic_now_ns();
  const pid_t pid = spawn({"--config", (dir_ / "live.yaml").string(), "--stats-out", stats.string()},
                          {"NOTIFY_SOCKET=" + notify.name()}, out);
  ASSERT_GT(pid, 0);
  const std::string ready = notify.wait_for("READY=1", 60'000);
  EXPECT_FALSE(ready.empty()) << "no READY=1 within 60 s; output:\n" << read_file(out);
  std::printf("READY after %.1f s: %s\n", rt::ms_from_ns(rt::monotonic_now_ns() - t_spawn) * 1e-3, ready.c_str());
  rt::sleep_for_ns(5000 * kMs);
  ASSERT_EQ(::kill(pid, SIGTERM), 0);
  const int rc = wait_exit(pid, 30'000);
  rt::sleep_for_ns(300 * kMs);  // candump reads what is still queued
  (void)sh("kill $(cat /tmp/candump.pid)");
  imu.stop_emitting();
  const std::string output = read_file(out);
  std::printf("--- vio-firmware output ---\n%s---\n", output.c_str());
  ASSERT_EQ(rc, 0) << "exit after SIGTERM";

  const std::string json = read_file(stats);
  const double imu_in = json_number(json, "imu_in");
  const double frames_in = json_number(json, "frames_in");
  const double can_out = json_number(json, "can_frames_out");
  EXPECT_GT(imu_in, 0.0) << json;
  EXPECT_GT(frames_in, 0.0) << json;
  EXPECT_GT(can_out, 0.0) << json;

  std::ifstream dump("/tmp/live-candump.log");
  std::size_t ours = 0, state = 0, other = 0;
  for (std::string line; std::getline(dump, line);) {
    std::smatch m;
    if (std::regex_search(line, m, std::regex(" vcan0 ([0-9A-F]{3})#"))) {
      const int id = std::stoi(m[1].str(), nullptr, 16);
      if (id >= 0x300 && id <= 0x322) ++ours;
      if (id == 0x300) ++state;
    } else {
      ++other;
    }
  }
  std::printf("stats: imu_in %.0f, frames_in %.0f, frames_dropped %.0f, poses_out %.0f, can_frames_out %.0f, "
              "can_frames_failed %.0f; candump: %zu VIO frames (%zu VIO_State), %zu other lines\n",
              imu_in, frames_in, json_number(json, "frames_dropped"), json_number(json, "poses_out"), can_out,
              json_number(json, "can_frames_failed"), ours, state, other);
  EXPECT_GT(state, 0U) << "candump saw no VIO_State on vcan0";
  EXPECT_LE(static_cast<double>(ours), can_out) << "candump saw more than was sent";
  EXPECT_GE(static_cast<double>(ours), 0.9 * can_out) << "frames counted as sent but not on the bus";
}

// VIO_Command on vcan0 from can-utils' cansend (another process on the bus, as a supervisor would
// be): the firmware's CAN receive thread takes it, the publisher answers with a VIO_CommandAck that
// candump sees, and a set origin shows in the decoded pose (the epoch after the ack at 0, the
// ResetCounter + 1); an unknown command is answered unknown_command.
TEST_F(FirmwareLiveHil, CansendCommandsAreAcknowledgedAndSetOriginMovesThePose) {
  VirtualImu imu;
  ASSERT_TRUE(imu.ok());
  ASSERT_FALSE(VirtualImu::hidraw_path().empty()) << "no hidraw node for the uhid device";
  imu.start_emitting();
  const fs::path dump = "/tmp/cmd-candump.log";
  ASSERT_EQ(sh(std::string(kCandump) + " -L vcan0 > " + dump.string() + " 2>&1 & echo $! > /tmp/candump.pid"), 0);
  rt::sleep_for_ns(300 * kMs);
  vio::test::NotifySocket notify("live_hil_cmd");
  ASSERT_TRUE(notify.bound());
  const fs::path out = dir_ / "cmd-out.txt";
  const fs::path stats = dir_ / "cmd-stats.json";
  const pid_t pid = spawn({"--config", (dir_ / "live.yaml").string(), "--stats-out", stats.string()},
                          {"NOTIFY_SOCKET=" + notify.name()}, out);
  ASSERT_GT(pid, 0);
  EXPECT_FALSE(notify.wait_for("READY=1", 60'000).empty()) << read_file(out);
  // The static start needs a still window (the virtual IMU is at rest); then a set origin is taken.
  rt::sleep_for_ns(4000 * kMs);
  EXPECT_EQ(sh("/usr/bin/cansend vcan0 320#0242"), 0);  // set origin, token 0x42
  rt::sleep_for_ns(500 * kMs);
  EXPECT_EQ(sh("/usr/bin/cansend vcan0 320#0733"), 0);  // no such command, token 0x33
  rt::sleep_for_ns(1000 * kMs);
  ASSERT_EQ(::kill(pid, SIGTERM), 0);
  const int rc = wait_exit(pid, 30'000);
  rt::sleep_for_ns(300 * kMs);
  (void)sh("kill $(cat /tmp/candump.pid)");
  imu.stop_emitting();
  std::printf("--- vio-firmware output ---\n%s---\n", read_file(out).c_str());
  ASSERT_EQ(rc, 0);

  // candump -L: "(t) vcan0 ID#DATA". Acks, and the VIO_State / VIO_PositionX/Y/Z around them.
  struct Line {
    int id;
    std::vector<std::uint8_t> data;
  };
  std::vector<Line> lines;
  std::ifstream in(dump);
  for (std::string line; std::getline(in, line);) {
    std::smatch m;
    if (!std::regex_search(line, m, std::regex(" vcan0 ([0-9A-F]{3})#([0-9A-F]*)"))) continue;
    Line l{std::stoi(m[1].str(), nullptr, 16), {}};
    const std::string hex = m[2].str();
    for (std::size_t k = 0; k + 1 < hex.size(); k += 2) l.data.push_back(static_cast<std::uint8_t>(std::stoi(hex.substr(k, 2), nullptr, 16)));
    l.data.resize(8, 0);
    lines.push_back(l);
  }
  std::vector<std::size_t> acks;
  for (std::size_t k = 0; k < lines.size(); ++k) {
    if (lines[k].id == 0x321) acks.push_back(k);
  }
  ASSERT_EQ(acks.size(), 2U) << "candump saw " << acks.size() << " VIO_CommandAck";
  vio_can_command_ack a{};
  vio_can_command_ack_decode(lines[acks[0]].data.data(), &a);
  EXPECT_EQ(a.command, VIO_CAN_COMMAND_SET_ORIGIN);
  EXPECT_EQ(a.token, 0x42);
  EXPECT_EQ(a.result, VIO_CAN_RESULT_ACCEPTED);
  vio_can_command_ack_decode(lines[acks[1]].data.data(), &a);
  EXPECT_EQ(a.command, 0x07);
  EXPECT_EQ(a.token, 0x33);
  EXPECT_EQ(a.result, VIO_CAN_RESULT_UNKNOWN_COMMAND);

  // The epoch before the ack and the one after it: ResetCounter + 1, and the position at the origin.
  auto state_near = [&](std::size_t from, int step, vio_can_state& st) {
    for (std::size_t k = from; k < lines.size(); k = static_cast<std::size_t>(static_cast<long>(k) + step)) {
      if (lines[k].id == 0x300) {
        vio_can_state_decode(lines[k].data.data(), &st);
        return k;
      }
      if (k == 0) break;
    }
    return lines.size();
  };
  vio_can_state before{}, after{};
  ASSERT_LT(state_near(acks[0], -1, before), lines.size());
  const std::size_t at = state_near(acks[0], +1, after);
  ASSERT_LT(at, lines.size());
  EXPECT_EQ(after.reset_counter, static_cast<std::uint8_t>(before.reset_counter + 1));
  double pos[3] = {1e9, 1e9, 1e9};
  for (std::size_t k = at + 1; k < lines.size() && k < at + 8; ++k) {
    if (lines[k].id < 0x301 || lines[k].id > 0x303) continue;
    vio_can_position_x px{};
    vio_can_position_x_decode(lines[k].data.data(), &px);  // X, Y, Z share the position layout
    if (px.seq == after.seq) pos[lines[k].id - 0x301] = px.position_x_m;
  }
  std::printf("set origin: ResetCounter %u -> %u, position after the ack %.3f %.3f %.3f m\n", before.reset_counter,
              after.reset_counter, pos[0], pos[1], pos[2]);
  for (double p : pos) EXPECT_LT(std::abs(p), 0.002) << "the first epoch after the ack is not at the origin";

  const std::string json = read_file(stats);
  const std::size_t obj = json.find("\"can_commands\": {");
  ASSERT_NE(obj, std::string::npos) << json;
  const std::string cmds = json.substr(obj, json.find('}', obj) - obj);
  EXPECT_EQ(json_number(cmds, "received"), 2.0) << cmds;
  EXPECT_EQ(json_number(cmds, "accepted"), 1.0) << cmds;
  EXPECT_EQ(json_number(cmds, "unknown"), 1.0) << cmds;
}

// Steps CLOCK_REALTIME by delta_s (as `date -s` or an NTP step would).
bool step_system_clock(int delta_s) {
  timespec now{};
  if (::clock_gettime(CLOCK_REALTIME, &now) != 0) return false;
  now.tv_sec += delta_s;
  return ::clock_settime(CLOCK_REALTIME, &now) == 0;
}

// Sensor-time stamps (us, unwrapped) of the VIO_State frames (id 0x300) in a candump -L log.
std::vector<std::uint64_t> state_stamps_us(const fs::path& log) {
  std::vector<std::uint64_t> out;
  std::ifstream dump(log);
  const std::regex state_line(" vcan0 300#([0-9A-F]{16})");
  for (std::string line; std::getline(dump, line);) {
    std::smatch m;
    if (!std::regex_search(line, m, state_line)) continue;
    std::uint8_t data[8];
    for (int k = 0; k < 8; ++k) data[k] = static_cast<std::uint8_t>(std::stoi(m[1].str().substr(2 * static_cast<std::size_t>(k), 2), nullptr, 16));
    vio_can_state st{};
    vio_can_state_decode(data, &st);
    out.push_back(out.empty() ? st.timestamp_us : vio_can_unwrap_timestamp_us(out.back(), st.timestamp_us));
  }
  return out;
}

// Everything in the firmware runs on CLOCK_MONOTONIC (issue 7: "clock step of the system clock must
// not matter"): stepped +1 h and then -2 h while it runs live, the pose stream does not notice.
TEST_F(FirmwareLiveHil, SystemClockStepsDoNotMatter) {
  VirtualImu imu;
  ASSERT_TRUE(imu.ok());
  imu.start_emitting();
  const fs::path dump = "/tmp/step-candump.log";
  ASSERT_EQ(sh(std::string(kCandump) + " -L vcan0 > " + dump.string() + " 2>&1 & echo $! > /tmp/candump.pid"), 0);
  rt::sleep_for_ns(300 * kMs);
  vio::test::NotifySocket notify("live_hil_step");
  ASSERT_TRUE(notify.bound());
  const fs::path out = dir_ / "step-out.txt";
  const fs::path stats = dir_ / "step-stats.json";
  const pid_t pid = spawn({"--config", (dir_ / "live.yaml").string(), "--stats-out", stats.string()},
                          {"NOTIFY_SOCKET=" + notify.name()}, out);
  ASSERT_GT(pid, 0);
  EXPECT_FALSE(notify.wait_for("READY=1", 60'000).empty()) << read_file(out);
  rt::sleep_for_ns(1500 * kMs);
  const bool forward = step_system_clock(3600);
  rt::sleep_for_ns(1500 * kMs);
  const bool back = step_system_clock(-7200);
  rt::sleep_for_ns(1500 * kMs);
  const bool restored = step_system_clock(3600);
  ASSERT_EQ(::kill(pid, SIGTERM), 0);
  const int rc = wait_exit(pid, 30'000);
  rt::sleep_for_ns(300 * kMs);
  (void)sh("kill $(cat /tmp/candump.pid)");
  imu.stop_emitting();
  ASSERT_TRUE(forward && back && restored) << "clock_settime(CLOCK_REALTIME) refused: " << std::strerror(errno);
  ASSERT_EQ(rc, 0) << read_file(out);

  const std::vector<std::uint64_t> t = state_stamps_us(dump);
  const double imu_in = json_number(read_file(stats), "imu_in");
  ASSERT_GT(t.size(), 500U) << "too few VIO_State frames for 4.5 s at 200 Hz";
  std::uint64_t max_step_us = 0;
  std::size_t not_increasing = 0;
  for (std::size_t k = 1; k < t.size(); ++k) {
    if (t[k] <= t[k - 1]) {
      ++not_increasing;
      continue;
    }
    max_step_us = std::max(max_step_us, t[k] - t[k - 1]);
  }
  std::printf("clock steps +1 h, -2 h, +1 h: %zu VIO_State frames (imu_in %.0f), stamps not increasing %zu, largest step "
              "%.1f ms, span %.2f s\n",
              t.size(), imu_in, not_increasing, static_cast<double>(max_step_us) * 1e-3,
              static_cast<double>(t.back() - t.front()) * 1e-6);
  EXPECT_EQ(not_increasing, 0U);
  // 5 ms at 200 Hz; the emulated guest's scheduling stretches it now and then, a clock step would
  // show as an hour.
  EXPECT_LT(max_step_us, 100'000U);
  EXPECT_GE(static_cast<double>(t.size()), 0.9 * imu_in) << "epochs missing on the bus";
}

TEST_F(FirmwareLiveHil, RecordingOfLiveSensorsReplays) {
  VirtualImu imu;
  ASSERT_TRUE(imu.ok());
  imu.start_emitting();
  const fs::path rec = dir_ / "live-rec";
  std::error_code ec;
  fs::remove_all(rec, ec);
  const fs::path out = dir_ / "rec-out.txt";
  const fs::path stats = dir_ / "rec-stats.json";
  const pid_t pid = spawn({"--config", (dir_ / "live.yaml").string(), "--record", rec.string(), "--duration", "4",
                           "--stats-out", stats.string()},
                          {}, out);
  ASSERT_GT(pid, 0);
  const int rc = wait_exit(pid, 90'000);
  imu.stop_emitting();
  std::printf("--- vio-firmware --record output ---\n%s---\n", read_file(out).c_str());
  ASSERT_EQ(rc, 0);
  const std::string json = read_file(stats);

  const EurocDataset ds = EurocDataset::open(rec);
  const std::size_t n_imu = ds.imu().size();
  const std::size_t n_frames = ds.cam0().frames().size();
  std::printf("recording: %zu IMU rows, %zu frames; stats imu_in %.0f frames_in %.0f\n", n_imu, n_frames,
              json_number(json, "imu_in"), json_number(json, "frames_in"));
  ASSERT_GT(n_imu, 50U);
  ASSERT_GT(n_frames, 3U);
  EXPECT_EQ(static_cast<double>(n_imu), json_number(json, "imu_recorded")) << json;
  EXPECT_EQ(static_cast<double>(n_frames), json_number(json, "frames_recorded")) << json;
  EXPECT_EQ(ds.cam0().info().width_px, 320);
  EXPECT_EQ(ds.cam0().info().height_px, 180);
  // The virtual IMU's values (pattern(): gyro (k, -k, 1234), accel (-100, 200, 2048) in LSB), scaled
  // by its feature report, body axes = sensor axes.
  for (std::size_t k = 0; k < n_imu; ++k) {
    const auto& r = ds.imu()[k];
    if (k > 0) {
      ASSERT_GT(r.t_ns, ds.imu()[k - 1].t_ns);
    }
    ASSERT_DOUBLE_EQ(r.gyro_rps[0], -r.gyro_rps[1]) << "row " << k;
    ASSERT_NEAR(r.gyro_rps[2], 1234 * 1.064225e-3, 1e-9) << "row " << k;
    ASSERT_NEAR(r.accel_mps2[0], -100 * 4.788403e-3, 1e-9) << "row " << k;
    ASSERT_NEAR(r.accel_mps2[2], 2048 * 4.788403e-3, 1e-9) << "row " << k;
  }
  const cv::Mat first = ds.cam0().load_image(0);
  EXPECT_EQ(first.cols, 320);
  EXPECT_EQ(first.rows, 180);
  double lo = 0, hi = 0;
  cv::minMaxLoc(first, &lo, &hi);
  EXPECT_LT(lo, hi) << "vivid's test pattern is not a flat image";
  // Frame times lie within the IMU's span give or take a frame (the recording replays merged).
  EXPECT_GT(ds.cam0().frames().back().t_ns, ds.imu().front().t_ns);

  // The recording replays: calibration from its sensor.yaml, every row through the pipeline.
  const fs::path rstats = dir_ / "replay-stats.json";
  const fs::path rout = dir_ / "replay-out.txt";
  const pid_t rp = spawn({"--replay", rec.string(), "--speed", "max", "--stats-out", rstats.string()}, {}, rout);
  ASSERT_GT(rp, 0);
  const int rrc = wait_exit(rp, 180'000);
  std::printf("--- vio-firmware --replay output ---\n%s---\n", read_file(rout).c_str());
  ASSERT_EQ(rrc, 0);
  const std::string rjson = read_file(rstats);
  EXPECT_EQ(json_number(rjson, "imu_in"), static_cast<double>(n_imu)) << rjson;
  EXPECT_EQ(json_number(rjson, "frames_in"), static_cast<double>(n_frames)) << rjson;
  EXPECT_EQ(json_number(rjson, "imu_dropped"), 0.0) << rjson;
}

}  // namespace
}  // namespace vio::drivers
