#include "run_stats.hpp"

#include <sys/resource.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>

namespace vio::firmware {
namespace {

std::string num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

// {p50, p99, p999, max} of a histogram of nanoseconds, in units of `unit_ns`.
std::string percentiles(const rt::LatencyHistogram::Summary& s, double unit_ns) {
  if (s.count == 0) return "null";
  auto u = [&](std::int64_t ns) { return num(static_cast<double>(ns) / unit_ns); };
  return "{\"p50\": " + u(s.p50) + ", \"p99\": " + u(s.p99) + ", \"p999\": " + u(s.p999) +
         ", \"max\": " + u(s.max) + "}";
}

std::string escape(const std::string& in) {
  std::string out;
  for (const char c : in) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(static_cast<unsigned char>(c)));
      out += buf;
    } else {
      out += c;
    }
  }
  return out;
}

}  // namespace

void fill_process_figures(RunStats& s) {
  rusage ru{};
  if (getrusage(RUSAGE_SELF, &ru) == 0) {
    auto sec = [](const timeval& tv) { return static_cast<double>(tv.tv_sec) + static_cast<double>(tv.tv_usec) * 1e-6; };
    s.cpu_total_s = sec(ru.ru_utime) + sec(ru.ru_stime);
    s.peak_rss_mb = static_cast<double>(ru.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux
  }
}

double observed_extrinsic_rotation_deg(const RunStats& s) {
  if (!s.extrinsic_estimated) return 0.0;
  double sq = 0.0;
  for (std::size_t i = 0; i < 3; ++i) {
    if (s.extrinsic_rotation_sigma_deg[i] < kObservedAxisSigmaDeg) sq += s.extrinsic_rotation_deg[i] * s.extrinsic_rotation_deg[i];
  }
  return std::sqrt(sq);
}

std::string to_json(const RunStats& s) {
  const auto& p = s.pipeline;
  std::ostringstream o;
  o << "{\n";
  o << "  \"frames_in\": " << p.frames_in << ",\n";
  o << "  \"frames_processed\": " << p.frames_processed << ",\n";
  o << "  \"frames_dropped\": " << p.frames_dropped << ",\n";
  o << "  \"imu_in\": " << p.imu_in << ",\n";
  o << "  \"imu_dropped\": " << p.imu_dropped << ",\n";
  o << "  \"out_of_order\": " << p.out_of_order << ",\n";
  const auto& pub = s.publisher;
  o << "  \"poses_out\": " << pub.poses << ",\n";
  o << "  \"epochs_out\": " << pub.epochs << ",\n";
  // Poses per second of sensor time (at --speed max the wall-clock rate says nothing about the board).
  o << "  \"pose_rate_hz\": " << (s.data_span_s > 0 ? num(static_cast<double>(pub.poses) / s.data_span_s) : "null") << ",\n";
  o << "  \"can_frames_out\": " << pub.can_frames_out << ",\n";
  o << "  \"can_frames_failed\": " << pub.can_frames_failed << ",\n";
  o << "  \"poses_not_written\": " << pub.poses_not_queued << ",\n";
  o << "  \"latency_imu_to_can_us\": " << percentiles(s.imu_to_can_ns, 1e3) << ",\n";
  o << "  \"frame_processing_ms\": " << percentiles(s.frame_processing_ns, 1e6) << ",\n";
  o << "  \"frame_cpu_ms\": " << percentiles(s.frame_cpu_ns, 1e6) << ",\n";
  o << "  \"frontend_ms\": " << percentiles(s.frontend_ns, 1e6) << ",\n";
  o << "  \"frame_handoff_ms\": " << percentiles(s.frame_handoff_ns, 1e6) << ",\n";
  o << "  \"cpu_s\": {\"total\": " << num(s.cpu_total_s);
  for (const auto& t : p.thread_cpu) o << ", \"" << escape(t.name) << "\": " << num(t.cpu_s);
  o << "},\n";
  o << "  \"wall_s\": " << num(s.wall_s) << ",\n";
  o << "  \"data_span_s\": " << num(s.data_span_s) << ",\n";
  o << "  \"peak_rss_mb\": " << num(s.peak_rss_mb) << ",\n";
  o << "  \"init_time_s\": " << (s.init_time_s >= 0 ? num(s.init_time_s) : "null") << ",\n";
  o << "  \"init_mode\": \""
    << (s.init_time_s < 0 ? "none" : s.dynamic_start ? "dynamic" : s.moving_start ? "moving" : "static") << "\",\n";
  o << "  \"time_offset_ms\": " << num(s.time_offset_ms) << ",\n";
  o << "  \"time_offset_sigma_ms\": " << (s.time_offset_sigma_ms >= 0 ? num(s.time_offset_sigma_ms) : "null") << ",\n";
  o << "  \"time_offset_clamps\": " << s.time_offset_clamps << ",\n";
  o << "  \"extrinsic_correction\": ";
  if (s.extrinsic_estimated) {
    auto triple = [](const std::array<double, 3>& v) {
      return "[" + num(v[0]) + ", " + num(v[1]) + ", " + num(v[2]) + "]";
    };
    o << "{\"rotation_deg\": " << triple(s.extrinsic_rotation_deg) << ", \"translation_m\": "
      << triple(s.extrinsic_translation_m) << ", \"rotation_sigma_deg\": " << triple(s.extrinsic_rotation_sigma_deg)
      << ", \"translation_sigma_m\": " << triple(s.extrinsic_translation_sigma_m)
      << ", \"observed_rotation_deg\": " << num(observed_extrinsic_rotation_deg(s)) << "},\n";
  } else {
    o << "null,\n";
  }
  o << "  \"reprojection_rms_px\": {\"mean\": " << num(s.reprojection_rms_px_mean)
    << ", \"recent\": " << num(s.reprojection_rms_px_recent) << "},\n";
  const SmootherSolveCounts& sv = s.solves;
  o << "  \"smoother_solves\": {\"count\": " << sv.solves << ", \"iterations_mean\": "
    << (sv.solves > 0 ? num(static_cast<double>(sv.iterations) / static_cast<double>(sv.solves)) : "null")
    << ", \"converged\": " << sv.converged << ", \"iteration_limit\": " << sv.iteration_limit
    << ", \"time_budget\": " << sv.time_budget << ", \"no_descent\": " << sv.no_descent << "},\n";
  o << "  \"reset_count\": " << s.estimator_resets << ",\n";
  // Inbound CAN (firmware/can/README.md "Commands"): every received VIO_Command is either answered
  // (accepted + rejected + unknown + malformed = acks), ignored (can.commands: false) or dropped.
  o << "  \"can_commands\": {\"received\": " << s.can_in.commands_received << ", \"accepted\": " << pub.commands_accepted
    << ", \"rejected\": " << pub.commands_rejected << ", \"unknown\": " << pub.commands_unknown
    << ", \"malformed\": " << pub.commands_malformed << ", \"ignored\": " << s.can_in.commands_ignored
    << ", \"dropped\": " << s.can_in.commands_dropped << ", \"acks_sent\": " << pub.acks_sent
    << ", \"acks_failed\": " << pub.acks_failed << ", \"origin_changes\": " << pub.origin_changes << "},\n";
  o << "  \"wheel_speed\": {\"received\": " << s.can_in.wheel_speed_received << ", \"lost\": " << s.can_in.wheel_speed_lost
    << ", \"malformed\": " << s.can_in.wheel_speed_malformed << ", \"ignored\": " << s.can_in.wheel_speed_ignored
    << ", \"used\": " << s.wheel_speeds_used << ", \"refused\": " << s.wheel_speeds_refused
    << ", \"dropped\": " << s.wheel_speeds_dropped << "},\n";
  const char* status_names[4] = {"initialising", "tracking", "inertial_only", "lost"};
  o << "  \"status_share\": {";
  for (std::size_t k = 0; k < 4; ++k) {
    const double share = pub.epochs > 0 ? static_cast<double>(pub.epochs_by_status[k]) / static_cast<double>(pub.epochs) : 0.0;
    o << (k ? ", " : "") << '"' << status_names[k] << "\": " << num(share);
  }
  o << "},\n";
  if (s.recording) {
    const SensorRecorderStats& r = *s.recording;
    o << "  \"recording\": {\"imu_recorded\": " << r.imu_recorded << ", \"imu_lost\": " << r.imu_lost
      << ", \"frames_recorded\": " << r.frames_recorded << ", \"frames_lost\": " << r.frames_lost
      << ", \"frames_unrecordable\": " << r.frames_unrecordable << ", \"rejected\": " << r.rejected
      << ", \"write_errors\": " << r.write_errors << "},\n";
  }
  o << "  \"threads\": [";
  for (std::size_t k = 0; k < p.thread_reports.size(); ++k) {
    o << (k ? ", " : "") << '"' << escape(p.thread_reports[k]) << '"';
  }
  o << "]\n}\n";
  return o.str();
}

std::string to_summary(const RunStats& s) {
  const auto& p = s.pipeline;
  std::ostringstream o;
  o << "frames: " << p.frames_in << " in, " << p.frames_processed << " processed, " << p.frames_dropped
    << " dropped\n";
  o << "imu:    " << p.imu_in << " in, " << p.imu_processed << " processed, " << p.imu_dropped << " dropped, "
    << p.out_of_order << " out of order\n";
  o << "data:   " << num(s.data_span_s) << " s of sensor time in " << num(s.wall_s) << " s wall ("
    << (s.wall_s > 0 ? num(s.data_span_s / s.wall_s) : "-") << "x real time)\n";
  if (s.frame_handoff_ns.count > 0) {
    o << "frame hand-off camera->estimator: p50 " << num(static_cast<double>(s.frame_handoff_ns.p50) * 1e-3)
      << " us, p99 " << num(static_cast<double>(s.frame_handoff_ns.p99) * 1e-3) << " us, max "
      << num(static_cast<double>(s.frame_handoff_ns.max) * 1e-3) << " us\n";
  }
  const auto& pub = s.publisher;
  o << "poses:  " << pub.poses << " of " << pub.epochs << " epochs (one per IMU sample) carried a pose; "
    << (s.data_span_s > 0 ? num(static_cast<double>(pub.poses) / s.data_span_s) : "-") << " Hz of sensor time; "
    << pub.can_frames_out << " CAN frames out, " << pub.can_frames_failed << " failed\n";
  if (s.imu_to_can_ns.count > 0) {
    o << (s.lossless ? "IMU sample -> CAN send (lossless replay: includes waiting for the estimator, not a real-time "
                       "latency): p50 "
                     : "latency IMU sample -> CAN send: p50 ")
      << num(static_cast<double>(s.imu_to_can_ns.p50) * 1e-3) << " us, p99 "
      << num(static_cast<double>(s.imu_to_can_ns.p99) * 1e-3) << " us, p99.9 "
      << num(static_cast<double>(s.imu_to_can_ns.p999) * 1e-3) << " us, max "
      << num(static_cast<double>(s.imu_to_can_ns.max) * 1e-3) << " us\n";
  }
  if (s.can_in.frames > 0) {
    o << "can in: " << s.can_in.commands_received << " commands (" << pub.commands_accepted << " accepted, "
      << pub.commands_rejected << " rejected, " << pub.commands_unknown << " unknown, " << pub.commands_malformed
      << " malformed, " << s.can_in.commands_ignored << " ignored); " << s.can_in.wheel_speed_received
      << " wheel speeds (" << s.can_in.wheel_speed_lost << " lost, " << s.can_in.wheel_speed_malformed << " malformed, "
      << s.can_in.wheel_speed_ignored << " ignored, " << s.wheel_speeds_used << " used by the smoother)\n";
  }
  const std::string init_mode =
      s.dynamic_start ? "dynamic start: structure from motion + alignment" : s.moving_start ? "moving start" : "static";
  o << "init:   " << (s.init_time_s >= 0 ? num(s.init_time_s) + " s after the first IMU sample (" + init_mode + ")" : "never")
    << "\n";
  if (s.solves.solves > 0) {
    const double n = static_cast<double>(s.solves.solves);
    auto one_decimal = [](double v) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.1f", v);
      return std::string(buf);
    };
    auto share = [&](std::uint64_t k) { return one_decimal(100.0 * static_cast<double>(k) / n); };
    o << "solves: " << s.solves.solves << ", " << one_decimal(static_cast<double>(s.solves.iterations) / n)
      << " iterations each on average; " << share(s.solves.converged) << " % converged, " << share(s.solves.iteration_limit)
      << " % at the iteration cap, " << share(s.solves.time_budget) << " % at the time budget, "
      << share(s.solves.no_descent) << " % without descent\n";
  }
  o << "td:     " << num(s.time_offset_ms) << " ms camera -> IMU"
    << (s.time_offset_sigma_ms >= 0 ? " (online estimate, sigma " + num(s.time_offset_sigma_ms) + " ms)" : " (calibration)")
    << (s.time_offset_clamps > 0 ? ", held at its bound in " + std::to_string(s.time_offset_clamps) + " steps" : "") << "\n";
  if (s.extrinsic_estimated) {
    auto norm = [](const std::array<double, 3>& v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); };
    o << "T_i_c:  online estimate, turned " << num(norm(s.extrinsic_rotation_deg)) << " deg (sigma "
      << num(norm(s.extrinsic_rotation_sigma_deg)) << ") and moved " << num(1e2 * norm(s.extrinsic_translation_m))
      << " cm (sigma " << num(1e2 * norm(s.extrinsic_translation_sigma_m)) << ") from the calibration\n";
    const double observed_deg = observed_extrinsic_rotation_deg(s);
    if (observed_deg > kSuspectExtrinsicDeg) {
      o << "        the calibration's T_i_c is off by about " << num(observed_deg)
        << " deg about the axes the motion observed: recalibrate the camera-IMU extrinsic\n";
    }
  }
  o << "cpu:    " << num(s.cpu_total_s) << " s total;";
  for (const auto& t : p.thread_cpu) o << ' ' << t.name << ' ' << num(t.cpu_s) << " s;";
  o << "\npeak RSS " << num(s.peak_rss_mb) << " MB\n";
  if (s.recording) {
    const SensorRecorderStats& r = *s.recording;
    o << "record: " << r.imu_recorded << " IMU samples, " << r.frames_recorded << " frames written; lost (writer behind) "
      << r.imu_lost << " IMU, " << r.frames_lost << " frames; " << r.frames_unrecordable << " unrecordable, "
      << r.rejected << " rejected, " << r.write_errors << " write errors\n";
  }
  return o.str();
}

std::string write_file_atomically(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "w");
  if (f == nullptr) return "cannot create '" + tmp + "': " + std::strerror(errno);
  const bool wrote = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  const bool closed = std::fclose(f) == 0;
  if (!wrote || !closed) {
    std::remove(tmp.c_str());
    return "writing '" + tmp + "' failed";
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string err = std::strerror(errno);
    std::remove(tmp.c_str());
    return "cannot rename '" + tmp + "' to '" + path + "': " + err;
  }
  return {};
}

}  // namespace vio::firmware
