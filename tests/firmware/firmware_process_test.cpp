// The vio-firmware executable as systemd and scripts see it: run on the real EuRoC micro dataset at
// real time, it says READY=1 and pings the watchdog on a NOTIFY_SOCKET the test owns, writes the
// statistics on SIGUSR1 while running, and on SIGTERM/SIGINT stops, flushes and exits 0 with
// STOPPING=1. Invalid configurations exit 6 before the dataset is opened; the configuration's CAN
// settings reach the CAN log.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "child_process.hpp"

namespace fs = std::filesystem;

namespace {

using vio::test::json_number;
using vio::test::read_file;
using vio::test::wait_exit;

const fs::path kBinary = VIO_FIRMWARE_BIN;
const fs::path kSourceDir = VIO_SOURCE_DIR;
const fs::path kDataset = fs::path(VIO_SHARED_DATA_DIR) / "euroc_micro_v101";

#if defined(__SANITIZE_THREAD__) || defined(__SANITIZE_ADDRESS__)
constexpr long kSlowdown = 4;
#else
constexpr long kSlowdown = 1;
#endif

std::size_t count_lines(const fs::path& p) {
  std::ifstream in(p);
  std::size_t n = 0;
  for (std::string line; std::getline(in, line);) ++n;
  return n;
}

// vio-firmware with args and extra environment: stdout to /dev/null, stderr to err_file.
pid_t spawn(const std::vector<std::string>& args, const std::vector<std::string>& extra_env, const fs::path& err_file) {
  vio::test::SpawnOptions o;
  o.extra_env = extra_env;
  o.stderr_file = err_file;
  return vio::test::spawn(kBinary, args, o);
}

int run_to_end(const std::vector<std::string>& args, const fs::path& err_file) {
  const pid_t pid = spawn(args, {}, err_file);
  return pid > 0 ? wait_exit(pid, 60'000) : -3;
}

bool skip_reason(std::string& why) {
#ifdef VIO_CROSSCOMPILING
  why = "cross build: the test would have to start an emulated child process";
  return true;
#else
  if (!fs::exists(kDataset / "mav0")) {
    why = "EuRoC micro dataset not found at " + kDataset.string() + " (shared data absent)";
    return true;
  }
  return false;
#endif
}

}  // namespace

TEST(FirmwareProcess, SystemdNotifyUsr1StatsAndSigtermStop) {
  std::string why;
  if (skip_reason(why)) GTEST_SKIP() << why;
  vio::test::ScratchDir dir("vio_process_test");
  vio::test::NotifySocket systemd("process_test");
  ASSERT_TRUE(systemd.bound());
  const fs::path stats = dir / "stats.json";
  const fs::path tum = dir / "traj.tum";
  const fs::path can = dir / "can.log";
  // WatchdogSec=1 s: a ping every 0.5 s. A sanitizer build runs the front end tens of times slower (a
  // frame can take most of a second under ThreadSanitizer), which a 1 s watchdog rightly calls a
  // stall: there the watchdog and the observation window are 4 times as long.
  const long watchdog_ms = 1000L * kSlowdown;
  const pid_t pid = spawn({"--replay", kDataset.string(), "--speed", "1", "--stats-out", stats.string(), "--trajectory-out",
                           tum.string(), "--can-log", can.string(), "--quiet"},
                          {"NOTIFY_SOCKET=" + systemd.name(), "WATCHDOG_USEC=" + std::to_string(watchdog_ms * 1000)},
                          dir / "stderr.txt");
  ASSERT_GT(pid, 0);
  std::vector<std::string> log;
  const std::string ready = systemd.wait_for("READY=1", 10'000, log);
  ASSERT_NE(ready, "") << "no READY=1; stderr: " << read_file(dir / "stderr.txt");
  EXPECT_NE(ready.find("STATUS=replaying"), std::string::npos) << ready;

  // Watchdog pings while the threads run (3 in 1.7 watchdog intervals).
  std::this_thread::sleep_for(std::chrono::milliseconds(watchdog_ms * 17 / 10));
  systemd.drain(log, 100);
  std::size_t pings = 0;
  for (const auto& m : log) pings += m.find("WATCHDOG=1") != std::string::npos ? 1 : 0;
  EXPECT_GE(pings, 2u);
  EXPECT_LE(pings, 4u);  // half of WatchdogSec, not every loop
  for (const auto& m : log) EXPECT_EQ(m.find("stalled"), std::string::npos) << m;

  // SIGUSR1: the statistics appear while it runs.
  EXPECT_FALSE(fs::exists(stats));
  ASSERT_EQ(::kill(pid, SIGUSR1), 0);
  for (int k = 0; k < 200 && !fs::exists(stats); ++k) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_TRUE(fs::exists(stats)) << "no statistics after SIGUSR1";
  const std::string live = read_file(stats);
  const double imu_live = json_number(live, "imu_in");
  EXPECT_GT(imu_live, 100.0) << live;  // > 0.5 s of 200 Hz
  EXPECT_NE(live.find("\"latency_imu_to_can_us\""), std::string::npos);
  EXPECT_EQ(::waitpid(pid, nullptr, WNOHANG), 0) << "SIGUSR1 must not stop it";

  // Poses start once the estimator has initialised (about 1.5 s of sensor time on this dataset, later
  // when its frames queue behind a slow build): ask for the statistics until more than 100 are out,
  // then stop it, so that the flush below has something to flush.
  double poses_live = 0.0;
  for (int k = 0; k < 300 && poses_live <= 100.0; ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    ASSERT_EQ(::kill(pid, SIGUSR1), 0);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    if (fs::exists(stats)) poses_live = json_number(read_file(stats), "poses_out");
  }
  EXPECT_GT(poses_live, 100.0) << "fewer than 100 poses after 60 s; stderr: " << read_file(dir / "stderr.txt");

  // SIGTERM: clean stop, flush, exit 0, STOPPING=1, final statistics.
  ASSERT_EQ(::kill(pid, SIGTERM), 0);
  EXPECT_EQ(wait_exit(pid, 10'000), 0) << read_file(dir / "stderr.txt");
  EXPECT_NE(systemd.wait_for("STOPPING=1", 1000, log), "");
  const std::string final_stats = read_file(stats);
  const double imu_final = json_number(final_stats, "imu_in");
  EXPECT_GT(imu_final, imu_live);
  EXPECT_LT(imu_final, 29120.0);  // stopped early, not at the end of the dataset
  EXPECT_EQ(json_number(final_stats, "imu_dropped"), 0.0);
  // Every published epoch reached the trajectory file (flushed), and the CAN log holds at least the
  // pose group (5 frames) of each.
  const std::size_t tum_lines = count_lines(tum);
  EXPECT_GT(tum_lines, 100u);
  EXPECT_GE(static_cast<double>(tum_lines), json_number(final_stats, "poses_out"));
  EXPECT_GE(count_lines(can), 5u * tum_lines);
  EXPECT_FALSE(fs::exists(dir / "stats.json.tmp"));
}

TEST(FirmwareProcess, SigintStopsCleanly) {
  std::string why;
  if (skip_reason(why)) GTEST_SKIP() << why;
  vio::test::ScratchDir dir("vio_process_test");
  vio::test::NotifySocket systemd("process_test");
  const pid_t pid = spawn({"--replay", kDataset.string(), "--speed", "1", "--stats-out", (dir / "s.json").string(), "--quiet"},
                          {"NOTIFY_SOCKET=" + systemd.name()}, dir / "stderr.txt");
  ASSERT_GT(pid, 0);
  std::vector<std::string> log;
  ASSERT_NE(systemd.wait_for("READY=1", 10'000, log), "");
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ASSERT_EQ(::kill(pid, SIGINT), 0);
  EXPECT_EQ(wait_exit(pid, 10'000), 0) << read_file(dir / "stderr.txt");
  EXPECT_GT(json_number(read_file(dir / "s.json"), "imu_in"), 0.0);
}

TEST(FirmwareProcess, InvalidConfigExitsSixBeforeOpeningTheDataset) {
#ifdef VIO_CROSSCOMPILING
  GTEST_SKIP() << "cross build";
#endif
  vio::test::ScratchDir dir("vio_process_test");
  std::ofstream(dir / "bad.yaml") << "sensors: {camera: {driver: replay}, imu: {driver: replay}}\nthreads:\n  imu: {priority: 120}\n";
  // The dataset does not exist: a config checked after opening it would exit 3.
  EXPECT_EQ(run_to_end({"--config", (dir / "bad.yaml").string(), "--replay", (dir / "no-such-dataset").string()}, dir / "err.txt"), 6);
  const std::string err = read_file(dir / "err.txt");
  EXPECT_NE(err.find("'threads.imu.priority': expected a whole number in [0, 99], got 120"), std::string::npos) << err;
  EXPECT_EQ(err.find("no-such-dataset"), std::string::npos) << err;

  EXPECT_EQ(run_to_end({"--check-config", (dir / "bad.yaml").string()}, dir / "err2.txt"), 6);
  EXPECT_EQ(run_to_end({"--check-config", (kSourceDir / "firmware/config/boards/replay-euroc.yaml").string()}, dir / "err3.txt"), 0);
  EXPECT_EQ(run_to_end({"--check-config", (dir / "missing.yaml").string()}, dir / "err4.txt"), 6);
  EXPECT_NE(read_file(dir / "err4.txt").find("missing.yaml: cannot read file"), std::string::npos);
  // The default live IMU (icm42688 on /dev/spidev0.0) is absent on a build machine: a valid live
  // configuration fails at the driver, naming the device (exit 4); a replay driver without --replay
  // is a usage error (2). The live drivers themselves run in the qemu guest (tests/hil/*_hil_test).
  const std::string calibration = "calibration: {camchain: " +
                                  (kSourceDir / "tests/firmware/data/kalibr_euroc_camchain-imucam.yaml").string() +
                                  ", imu: " + (kSourceDir / "tests/firmware/data/kalibr_imu_flat.yaml").string() + "}\n";
  std::ofstream(dir / "live.yaml") << calibration;
  EXPECT_EQ(run_to_end({"--config", (dir / "live.yaml").string()}, dir / "err5.txt"), 4);
  EXPECT_NE(read_file(dir / "err5.txt").find("IMU did not start: spidev /dev/spidev0.0"), std::string::npos)
      << read_file(dir / "err5.txt");
  std::ofstream(dir / "half.yaml") << "sensors: {imu: {driver: replay}}\n" << calibration;
  EXPECT_EQ(run_to_end({"--config", (dir / "half.yaml").string()}, dir / "err6.txt"), 2);
}

TEST(FirmwareProcess, ConfigurationReachesThePipelineAndCan) {
  std::string why;
  if (skip_reason(why)) GTEST_SKIP() << why;
  vio::test::ScratchDir dir("vio_process_test");
  // Base 0x400, pose group at 100 Hz (every 2nd IMU sample), no twist frames, interface name canX.
  std::ofstream(dir / "cfg.yaml") << "sensors: {camera: {driver: replay}, imu: {driver: replay}}\n"
                                     "can: {interface: canX, base_id: 0x400, pose_rate_hz: 100, twist_rate_hz: 0}\n"
                                     "threads: {imu: {cpu: 0}}\n";
  const fs::path can = dir / "can.log";
  ASSERT_EQ(run_to_end({"--config", (dir / "cfg.yaml").string(), "--replay", kDataset.string(), "--speed", "max", "--can-log",
                        can.string(), "--stats-out", (dir / "s.json").string(), "--quiet"},
                       dir / "err.txt"),
            0)
      << read_file(dir / "err.txt");
  std::ifstream in(can);
  std::size_t state = 0, position_x = 0, other = 0;
  for (std::string line; std::getline(in, line);) {
    if (line.find(" canX 400#") != std::string::npos) ++state;
    else if (line.find(" canX 401#") != std::string::npos) ++position_x;
    else ++other;
  }
  const double epochs = json_number(read_file(dir / "s.json"), "imu_in");
  ASSERT_GT(epochs, 1000.0);
  EXPECT_NEAR(static_cast<double>(state), epochs / 2.0, 1.0);
  EXPECT_EQ(state, position_x);
  EXPECT_EQ(other, 3 * state);  // PositionY, PositionZ, Orientation; no Velocity/AngularRate (twist 0)
}

TEST(FirmwareProcess, OnlineExtrinsicReachesTheStatistics) {
  // estimator.smoother.estimate_extrinsics from the file to the statistics and the summary: the
  // correction object instead of null (run_stats_test covers null). Parked (the micro dataset), the
  // motion observes no axis: no recalibration advice.
  std::string why;
  if (skip_reason(why)) GTEST_SKIP() << why;
  vio::test::ScratchDir dir("vio_process_extrinsic");
  std::ofstream(dir / "cfg.yaml") << "sensors: {camera: {driver: replay}, imu: {driver: replay}}\n"
                                     "estimator: {smoother: {estimate_extrinsics: true}}\n";
  vio::test::SpawnOptions o;
  o.stdout_file = dir / "out.txt";
  o.stderr_file = dir / "err.txt";
  const pid_t pid = vio::test::spawn(kBinary,
                                     {"--config", (dir / "cfg.yaml").string(), "--replay", kDataset.string(), "--speed",
                                      "max", "--stats-out", (dir / "s.json").string()},
                                     o);
  ASSERT_EQ(pid > 0 ? wait_exit(pid, 60'000 * kSlowdown) : -3, 0) << read_file(dir / "err.txt");
  const std::string json = read_file(dir / "s.json"), summary = read_file(dir / "out.txt");
  EXPECT_NE(json.find("\"extrinsic_correction\": {\"rotation_deg\": ["), std::string::npos) << json;
  EXPECT_EQ(json_number(json, "observed_rotation_deg"), 0.0) << json;
  EXPECT_NE(summary.find("T_i_c:  online estimate"), std::string::npos) << summary;
  EXPECT_EQ(summary.find("recalibrate"), std::string::npos) << summary;
  // How the smoother's solves ended reaches both too: one solve per frame after the start.
  const std::string solves_key = "\"smoother_solves\": {\"count\": ";
  const std::size_t at = json.find(solves_key);
  ASSERT_NE(at, std::string::npos) << json;
  EXPECT_GT(std::stod(json.substr(at + solves_key.size())), 50.0) << json;
  EXPECT_NE(summary.find("solves: "), std::string::npos) << summary;
}
