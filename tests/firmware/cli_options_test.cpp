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
