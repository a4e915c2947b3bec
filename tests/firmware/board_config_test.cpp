// The board configuration mapped onto the pipeline threads and the CAN encoder (firmware/app).
#include "board_config.hpp"

#include <gtest/gtest.h>

#include "vio/firmware/pose_can_encoder.hpp"

using vio::firmware::FirmwareConfig;

TEST(BoardConfig, ThreadsFromTheConfigAndNoFifoAtMaxSpeed) {
  FirmwareConfig c;
  c.threads.imu = {3, 85};
  c.threads.publisher = {3, 84};
  c.threads.camera = {2, 70};
  c.threads.estimator = {1, 0};
  const auto paced = vio::firmware::pipeline_config(c, true);
  EXPECT_EQ(paced.imu_thread.cpu, 3);
  EXPECT_EQ(paced.imu_thread.fifo_priority, 85);
  EXPECT_EQ(paced.publisher_thread.fifo_priority, 84);
  EXPECT_EQ(paced.camera_thread.cpu, 2);
  EXPECT_EQ(paced.estimator_thread.fifo_priority, 0);
  EXPECT_EQ(paced.imu_thread.name, "vio-imu");  // names stay the pipeline's
  const auto max_speed = vio::firmware::pipeline_config(c, false);
  EXPECT_EQ(max_speed.imu_thread.cpu, 3);
  EXPECT_EQ(max_speed.imu_thread.fifo_priority, 0);
  EXPECT_EQ(max_speed.publisher_thread.fifo_priority, 0);

  // Defaults = what vio-firmware used before it had a configuration file.
  const auto d = vio::firmware::pipeline_config(FirmwareConfig{}, true);
  EXPECT_EQ(d.imu_thread.fifo_priority, 80);
  EXPECT_EQ(d.publisher_thread.fifo_priority, 78);
  EXPECT_EQ(d.camera_thread.fifo_priority, 70);
  EXPECT_EQ(d.estimator_thread.fifo_priority, 60);
  EXPECT_EQ(d.imu_thread.cpu, -1);
}

TEST(BoardConfig, CanReceiveThreadFromThreadsCanRx) {
  FirmwareConfig c;
  c.can.base_id = 0x400;
  c.threads.publisher = {3, 78};
  c.threads.can_rx = {2, 40};
  const auto paced = vio::firmware::inbound_can_config(c, true);
  EXPECT_EQ(paced.thread.name, "vio-can-rx");
  EXPECT_EQ(paced.thread.cpu, 2);
  EXPECT_EQ(paced.thread.fifo_priority, 40);
  EXPECT_EQ(paced.base_id, 0x400U);
  const auto max_speed = vio::firmware::inbound_can_config(c, false);
  EXPECT_EQ(max_speed.thread.cpu, 2);
  EXPECT_EQ(max_speed.thread.fifo_priority, 0);
  // Default: one below the publisher's default, on any CPU.
  const auto d = vio::firmware::inbound_can_config(FirmwareConfig{}, true);
  EXPECT_EQ(d.thread.fifo_priority, 77);
  EXPECT_EQ(d.thread.cpu, -1);
}

TEST(BoardConfig, CanRatesBecomeEpochDividers) {
  const vio::firmware::PoseCanConfig d = vio::firmware::pose_can_config(FirmwareConfig{});
  const vio::firmware::PoseCanConfig encoder_default;
  EXPECT_EQ(d.classic_divider, encoder_default.classic_divider);  // 200 Hz pose, 50 Hz twist
  EXPECT_EQ(d.fd_divider, 0);
  EXPECT_EQ(d.base_id, 0x300u);

  FirmwareConfig c;
  c.sensors.imu.rate_hz = 400.0;
  c.can.pose_rate_hz = 100.0;
  c.can.twist_rate_hz = 25.0;
  c.can.base_id = 0x123;
  c.can.fd = true;
  auto p = vio::firmware::pose_can_config(c);
  EXPECT_EQ(p.classic_divider, (std::array<std::uint16_t, 7>{4, 4, 4, 4, 4, 16, 16}));
  EXPECT_EQ(p.fd_divider, 4);
  EXPECT_EQ(p.base_id, 0x123u);
  EXPECT_NO_THROW(vio::firmware::validate(p));

  c.can.classic = false;
  c.can.twist_rate_hz = 0.0;
  p = vio::firmware::pose_can_config(c);
  EXPECT_EQ(p.classic_divider, (std::array<std::uint16_t, 7>{}));
  EXPECT_EQ(p.fd_divider, 4);
  EXPECT_NO_THROW(vio::firmware::validate(p));
}

#include "cli_options.hpp"

TEST(BoardConfigCli, CheckConfigAndLiveConfig) {
  const auto check = vio::firmware::parse_cli({"--check-config", "board.yaml"});
  ASSERT_TRUE(check.options);
  EXPECT_EQ(check.options->check_config, "board.yaml");
  EXPECT_TRUE(check.options->replay_dir.empty());
  const auto both = vio::firmware::parse_cli({"--check-config", "board.yaml", "--replay", "ds"});
  EXPECT_FALSE(both.options);
  EXPECT_EQ(both.exit_code, 2);
  EXPECT_NE(both.message.find("--check-config runs nothing"), std::string::npos);
  // --config alone is the live form (the sensors it names); the usage lists it and the exit codes.
  const auto live = vio::firmware::parse_cli({"--config", "board.yaml"});
  ASSERT_TRUE(live.options);
  EXPECT_EQ(live.options->config_file, "board.yaml");
  const std::string usage = vio::firmware::cli_usage();
  EXPECT_NE(usage.find("--check-config FILE"), std::string::npos);
  EXPECT_NE(usage.find("6 invalid configuration"), std::string::npos);
  EXPECT_NE(usage.find("SIGUSR1"), std::string::npos);
}
