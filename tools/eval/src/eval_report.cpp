#include "vio/tools/eval/eval_report.hpp"

#include <cmath>
#include <cstdio>
#include <ostream>
#include <string>

namespace vio::tools {

namespace {

std::string fmt(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

// JSON number: shortest round-trip text; null for non-finite values (JSON has no NaN).
std::string num(double v) {
  if (!std::isfinite(v)) {
    return "null";
  }
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string str(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    switch (c) {
      case '"':
        o += "\\\"";
        break;
      case '\\':
        o += "\\\\";
        break;
      case '\n':
        o += "\\n";
        break;
      case '\t':
        o += "\\t";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(c));
          o += buf;
        } else {
          o += c;
        }
    }
  }
  return o + "\"";
}

std::string stats_json(const core::ErrorStatistics& s) {
  return "{\"rmse\": " + num(s.rmse) + ", \"mean\": " + num(s.mean) + ", \"median\": " + num(s.median) +
         ", \"std\": " + num(s.std) + ", \"min\": " + num(s.min) + ", \"max\": " + num(s.max) +
         ", \"count\": " + std::to_string(s.count) + "}";
}

}  // namespace

void print_table(std::ostream& out, const EvalResult& r) {
  out << "ground truth: " << r.gt_path << " (" << core::to_string(r.gt_format) << ", " << r.gt_poses << " poses)\n"
      << "estimate:     " << r.est_path << " (" << core::to_string(r.est_format) << ", " << r.est_poses << " poses)\n"
      << "matched poses: " << r.matched.size();
  if (r.matched.gt.has_timestamps) {
    out << " (tolerance " << r.tolerance_s << " s, offset " << r.offset_s << " s)";
  } else {
    out << " (by index)";
  }
  out << "\nalignment: " << core::to_string(r.alignment);
  if (r.align_frames > 0) {
    out << " (first " << r.align_frames << " poses)";
  }
  if (r.alignment == core::AlignmentType::kSim3) {
    out << ", scale " << fmt(r.T_gt_est.scale, 6);
  }
  out << "\nground-truth length: " << fmt(r.length_m, 3) << " m\n\n";
  out << "ATE              rmse       mean     median        std        max\n";
  const auto row = [&out](const char* name, const core::ErrorStatistics& s, int d) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "%-12s %10s %10s %10s %10s %10s\n", name, fmt(s.rmse, d).c_str(),
                  fmt(s.mean, d).c_str(), fmt(s.median, d).c_str(), fmt(s.std, d).c_str(), fmt(s.max, d).c_str());
    out << buf;
  };
  row("trans [m]", r.ate.translation, 4);
  row("rot [deg]", r.ate.rotation, 3);
  out << "\nRPE (rpg: all pairs at each travelled distance; mean [median])\n"
      << "  distance [m]   pairs    trans [%]            rot [deg/m]\n";
  for (const core::RelativeErrors& e : r.rpe) {
    char buf[200];
    std::snprintf(buf, sizeof buf, "  %12.2f %7zu    %-20s %s\n", e.distance_m, e.pairs,
                  e.pairs ? (fmt(e.translation_pct_stats.mean, 3) + " [" + fmt(e.translation_pct_stats.median, 3) + "]").c_str() : "-",
                  e.pairs ? (fmt(e.rotation_deg_per_m_stats.mean, 4) + " [" + fmt(e.rotation_deg_per_m_stats.median, 4) + "]").c_str() : "-");
    out << buf;
  }
  for (const std::string& w : r.warnings) {
    out << "warning: " << w << '\n';
  }
}

void write_json(std::ostream& out, const EvalResult& r) {
  const core::Similarity3& T = r.T_gt_est;
  const Eigen::Quaterniond q(T.R);
  out << "{\n"
      << "  \"gt_file\": " << str(r.gt_path) << ",\n"
      << "  \"est_file\": " << str(r.est_path) << ",\n"
      << "  \"gt_format\": " << str(std::string(core::to_string(r.gt_format))) << ",\n"
      << "  \"est_format\": " << str(std::string(core::to_string(r.est_format))) << ",\n"
      << "  \"gt_poses\": " << r.gt_poses << ",\n"
      << "  \"est_poses\": " << r.est_poses << ",\n"
      << "  \"tolerance_s\": " << num(r.tolerance_s) << ",\n"
      << "  \"offset_s\": " << num(r.offset_s) << ",\n"
      << "  \"alignment\": " << str(std::string(core::to_string(r.alignment))) << ",\n"
      << "  \"align_frames\": " << r.align_frames << ",\n"
      << "  \"matched_poses\": " << r.matched.size() << ",\n"
      << "  \"length_m\": " << num(r.length_m) << ",\n"
      << "  \"scale\": " << num(T.scale) << ",\n"
      << "  \"transform_gt_est\": {\"scale\": " << num(T.scale) << ", \"t\": [" << num(T.t.x()) << ", "
      << num(T.t.y()) << ", " << num(T.t.z()) << "], \"q_xyzw\": [" << num(q.x()) << ", " << num(q.y()) << ", "
      << num(q.z()) << ", " << num(q.w()) << "], \"R\": [";
  for (Eigen::Index i = 0; i < 3; ++i) {
    out << (i ? ", " : "") << "[" << num(T.R(i, 0)) << ", " << num(T.R(i, 1)) << ", " << num(T.R(i, 2)) << "]";
  }
  out << "]},\n"
      << "  \"ate_translation_m\": " << stats_json(r.ate.translation) << ",\n"
      << "  \"ate_rotation_deg\": " << stats_json(r.ate.rotation) << ",\n"
      << "  \"rpe\": [";
  for (std::size_t k = 0; k < r.rpe.size(); ++k) {
    const core::RelativeErrors& e = r.rpe[k];
    const bool any = e.pairs > 0;
    out << (k ? "," : "") << "\n    {\"distance_m\": " << num(e.distance_m) << ", \"pairs\": " << e.pairs
        << ", \"translation_pct\": " << (any ? num(e.translation_pct_stats.mean) : "null")
        << ", \"rotation_deg_per_m\": " << (any ? num(e.rotation_deg_per_m_stats.mean) : "null")
        << ",\n     \"translation_pct_stats\": " << stats_json(e.translation_pct_stats)
        << ",\n     \"rotation_deg_per_m_stats\": " << stats_json(e.rotation_deg_per_m_stats) << "}";
  }
  out << (r.rpe.empty() ? "" : "\n  ") << "],\n  \"warnings\": [";
  for (std::size_t k = 0; k < r.warnings.size(); ++k) {
    out << (k ? ", " : "") << str(r.warnings[k]);
  }
  out << "]\n}\n";
}

}  // namespace vio::tools
