#include "cli_options.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>

namespace vio::firmware {

const char* cli_usage() {
  return "usage: vio-firmware --replay DIR [--config FILE] [--speed 1|N|max] [--mono] [--trajectory-out F.tum]\n"
         "                    [--can-log F.log] [--can-in F.log] [--stats-out F.json] [--quiet]\n"
         "       vio-firmware --config FILE [--record DIR] [--duration S] [--trajectory-out F.tum]\n"
         "                    [--can-log F.log] [--stats-out F.json] [--quiet]      (live sensors)\n"
         "       vio-firmware --check-config FILE\n"
         "  --replay DIR        replay a EuRoC/ASL dataset (DIR holds mav0/) through the real-time pipeline\n"
         "  --config FILE       YAML board configuration (docs/config.md; examples in\n"
         "                      /usr/share/doc/vio-firmware/examples). In a replay its calibration, when\n"
         "                      given, replaces the dataset's sensor.yaml; threads, CAN ids and rates apply\n"
         "  --check-config FILE validate FILE, print the resolved configuration and exit\n"
         "  --speed S           1 = real time (default), N = N times faster, max = as fast as possible\n"
         "  --mono              replay cam0 only, also when the dataset has cam1 (stereo is the default then)\n"
         "  --trajectory-out F  write every published pose as TUM lines (t x y z qx qy qz qw)\n"
         "  --can-log F         write the CAN frames in candump -l format (live: instead of can.interface)\n"
         "  --can-in F          replay: receive the frames of candump -l log F (VIO_Command, VIO_WheelSpeed), each\n"
         "                      when the replay reaches its time stamp (dataset clock in seconds, EuRoC ns / 1e9)\n"
         "  --stats-out F       write run statistics as one JSON object at exit\n"
         "  --record DIR        live: also write the camera and IMU streams to DIR as a EuRoC dataset\n"
         "                      (mav0/, with sensor.yaml from the calibration) for a later --replay DIR\n"
         "  --duration S        stop after S seconds, as on SIGTERM (e.g. a recording of fixed length)\n"
         "  --quiet             print only errors\n"
         "signals: SIGTERM/SIGINT stop cleanly (flush, statistics, exit 0); SIGUSR1 writes the statistics\n"
         "         now. Under systemd (Type=notify) it sends READY, WATCHDOG pings and STOPPING.\n"
         "exit codes: 0 ok, 2 bad arguments, 3 unreadable input, 4 a driver did not start,\n"
         "            5 an output could not be written, 6 invalid configuration (nothing was touched)\n";
}

CliParse parse_cli(const std::vector<std::string>& args) {
  CliParse r;
  CliOptions o;
  auto fail = [&](const std::string& msg) {
    r.message = "vio-firmware: " + msg + "\n" + cli_usage();
    r.exit_code = 2;
    return r;
  };
  for (std::size_t k = 0; k < args.size(); ++k) {
    const std::string& a = args[k];
    if (a == "-h" || a == "--help") {
      r.message = cli_usage();
      return r;
    }
    if (a == "--quiet") {
      o.quiet = true;
      continue;
    }
    if (a == "--mono") {
      o.mono = true;
      continue;
    }
    std::string* target = nullptr;
    std::string speed;
    std::string duration;
    if (a == "--replay") target = &o.replay_dir;
    else if (a == "--config") target = &o.config_file;
    else if (a == "--check-config") target = &o.check_config;
    else if (a == "--trajectory-out") target = &o.trajectory_out;
    else if (a == "--can-log") target = &o.can_log;
    else if (a == "--can-in") target = &o.can_in;
    else if (a == "--stats-out") target = &o.stats_out;
    else if (a == "--record") target = &o.record_dir;
    else if (a == "--duration") target = &duration;
    else if (a == "--speed") target = &speed;
    else return fail("unknown option '" + a + "'");
    if (k + 1 >= args.size() || args[k + 1].empty()) return fail(a + " needs a value");
    *target = args[++k];
    if (a == "--duration") {
      char* end = nullptr;
      errno = 0;
      const double v = std::strtod(duration.c_str(), &end);
      if (errno != 0 || end == duration.c_str() || *end != '\0' || !std::isfinite(v) || v <= 0.0) {
        return fail("--duration expects a positive number of seconds, got '" + duration + "'");
      }
      o.duration_s = v;
    }
    if (a == "--speed") {
      if (speed == "max") {
        o.speed = 0.0;
      } else {
        char* end = nullptr;
        errno = 0;
        const double v = std::strtod(speed.c_str(), &end);
        if (errno != 0 || end == speed.c_str() || *end != '\0' || !std::isfinite(v) || v <= 0.0) {
          return fail("--speed expects a positive number or 'max', got '" + speed + "'");
        }
        o.speed = v;
      }
    }
  }
  if (!o.check_config.empty()) {
    if (!o.replay_dir.empty()) return fail("--check-config runs nothing: give it alone, without --replay");
    r.options = o;
    return r;
  }
  if (!o.record_dir.empty() && !o.replay_dir.empty()) {
    return fail("--record records live sensors: give it with --config FILE, without --replay");
  }
  if (!o.can_in.empty() && o.replay_dir.empty()) {
    return fail("--can-in replays received CAN frames: give it with --replay DIR (live, frames come from can.interface)");
  }
  if (o.replay_dir.empty() && o.config_file.empty()) {
    return fail("no input: give --replay DIR, or --config FILE for the live sensors it names");
  }
  r.options = o;
  return r;
}

}  // namespace vio::firmware
