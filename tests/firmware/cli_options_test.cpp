#include "cli_options.hpp"

#include <gtest/gtest.h>

using vio::firmware::parse_cli;

TEST(CliOptions, ParsesTheReplayContract) {
  const auto r = parse_cli({"--replay", "ds", "--speed", "max", "--stats-out", "s.json", "--trajectory-out",
                            "t.tum", "--can-log", "c.log", "--config", "c.yaml"});
  ASSERT_TRUE(r.options);
  EXPECT_EQ(r.options->replay_dir, "ds");
  EXPECT_EQ(r.options->speed, 0.0);
  EXPECT_EQ(r.options->stats_out, "s.json");
  EXPECT_EQ(r.options->trajectory_out, "t.tum");
  EXPECT_EQ(r.options->can_log, "c.log");
  EXPECT_EQ(r.options->config_file, "c.yaml");
  EXPECT_EQ(parse_cli({"--replay", "ds", "--speed", "2.5"}).options->speed, 2.5);
}

TEST(CliOptions, ErrorsNameTheProblem) {
  auto bad = [](std::vector<std::string> a) { return parse_cli(a); };
  EXPECT_NE(bad({"--replay", "d", "--speed", "fast"}).message.find("--speed expects a positive number or 'max', got 'fast'"),
            std::string::npos);
  EXPECT_NE(bad({"--replay", "d", "--speed", "-1"}).message.find("got '-1'"), std::string::npos);
  EXPECT_NE(bad({"--replay"}).message.find("--replay needs a value"), std::string::npos);
  EXPECT_NE(bad({"--frobnicate"}).message.find("unknown option '--frobnicate'"), std::string::npos);
  EXPECT_NE(bad({}).message.find("no input"), std::string::npos);
  EXPECT_EQ(bad({"--frobnicate"}).exit_code, 2);
  const auto help = parse_cli({"--help"});
  EXPECT_FALSE(help.options);
  EXPECT_EQ(help.exit_code, 0);
}

TEST(CliOptions, ParsesTheLiveAndRecordContract) {
  const auto r = parse_cli({"--config", "c.yaml", "--record", "rec", "--duration", "12.5", "--can-log", "c.log"});
  ASSERT_TRUE(r.options);
  EXPECT_EQ(r.options->record_dir, "rec");
  EXPECT_EQ(r.options->duration_s, 12.5);
  EXPECT_TRUE(r.options->replay_dir.empty());
  EXPECT_EQ(parse_cli({"--config", "c.yaml"}).options->duration_s, 0.0) << "no --duration: until SIGTERM";
  const auto bad_duration = parse_cli({"--config", "c.yaml", "--duration", "0"});
  EXPECT_FALSE(bad_duration.options);
  EXPECT_NE(bad_duration.message.find("--duration expects a positive number of seconds, got '0'"), std::string::npos);
  const auto record_replay = parse_cli({"--replay", "ds", "--record", "rec"});
  EXPECT_FALSE(record_replay.options);
  EXPECT_EQ(record_replay.exit_code, 2);
  EXPECT_NE(record_replay.message.find("--record records live sensors"), std::string::npos);
}
