#pragma once
// Exit codes of vio-firmware: a contract scripts and systemd rely on (README "Replay", docs/config.md).
// systemd's Restart=on-failure restarts on any of the non-zero ones; RestartPreventExitStatus= in
// the unit lists the ones a restart cannot cure (usage and configuration errors).
namespace vio::firmware {

inline constexpr int kExitOk = 0;        // finished, or stopped by SIGTERM/SIGINT
inline constexpr int kExitUsage = 2;     // bad command line
inline constexpr int kExitInput = 3;     // the dataset / an input could not be read, an output not created
inline constexpr int kExitDriver = 4;    // a driver (sensor) did not start
inline constexpr int kExitOutput = 5;    // an output could not be written
inline constexpr int kExitConfig = 6;    // the board configuration is invalid (nothing was touched)

}  // namespace vio::firmware
