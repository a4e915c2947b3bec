#pragma once
// Command line of vio-firmware. The flags are a contract other scripts rely on:
//   vio-firmware --replay DIR [--config FILE] [--speed 1|N|max] [--trajectory-out F.tum]
//                [--can-log F.log] [--can-in F.log] [--stats-out F.json]
//   vio-firmware --config FILE [--record DIR] [--duration S] [--can-log F.log] ...   (live sensors)
//   vio-firmware --check-config FILE     (validate, print the resolved configuration, exit 0 or 6)
#include <optional>
#include <string>
#include <vector>

namespace vio::firmware {

struct CliOptions {
  std::string replay_dir;      // EuRoC/ASL dataset to replay (hardware-in-loop)
  std::string config_file;     // YAML board configuration; optional for a replay
  std::string check_config;    // --check-config FILE: validate and print, run nothing
  double speed = 1.0;          // multiple of real time; 0 = as fast as the pipeline goes ("max")
  std::string trajectory_out;  // TUM file of every published pose
  std::string can_log;         // candump -l log of what would go on the bus
  std::string can_in;          // replay only: candump -l log of frames received (VIO_Command, VIO_WheelSpeed)
  std::string stats_out;       // JSON statistics at exit
  std::string record_dir;      // live only: write the camera + IMU streams here as a EuRoC dataset
  double duration_s = 0.0;     // > 0: stop after this many seconds of running (as on SIGTERM)
  bool quiet = false;
  bool mono = false;           // replay cam0 only even when the dataset has cam1
};

struct CliParse {
  std::optional<CliOptions> options;  // empty on error or --help
  std::string message;                // the error, or the usage text for --help
  int exit_code = 0;                  // 0 for --help, 2 (kExitUsage) for a usage error
};

CliParse parse_cli(const std::vector<std::string>& args);
const char* cli_usage();

}  // namespace vio::firmware
