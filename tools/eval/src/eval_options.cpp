#include "vio/tools/eval/eval_options.hpp"

#include "vio/core/trajectory/association.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <string_view>

namespace vio::tools {

namespace {

double parse_double(const std::string& option, std::string_view text) {
  double value = 0.0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (text.empty() || ec != std::errc{} || ptr != end || !std::isfinite(value)) {
    throw UsageError(option + ": expected a number, got '" + std::string(text) + "'");
  }
  return value;
}

std::size_t parse_count(const std::string& option, std::string_view text) {
  std::size_t value = 0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (text.empty() || ec != std::errc{} || ptr != end) {
    throw UsageError(option + ": expected a non-negative integer, got '" + std::string(text) + "'");
  }
  return value;
}

core::TrajectoryFormat parse_format(const std::string& option, const std::string& text) {
  const auto f = core::trajectory_format_from_string(text);
  if (!f) {
    throw UsageError(option + ": expected tum, euroc or kitti, got '" + text + "'");
  }
  return *f;
}

}  // namespace

std::string usage_text() {
  return "usage: vio-eval --gt FILE --est FILE [options]\n"
         "Accuracy of an estimated trajectory against ground truth (Zhang & Scaramuzza, IROS 2018).\n"
         "Formats (detected from content/extension): TUM (t x y z qx qy qz qw), EuRoC ground-truth CSV\n"
         "(ns, p, q_wxyz, ...), KITTI (12 numbers, 3x4 pose, matched by index).\n"
         "  --align posyaw|se3|sim3|none  alignment of the estimate (default posyaw, the VIO 4-DoF)\n"
         "  --align-frames N              align with the first N matched poses only (default: all)\n"
         "  --tolerance S                 max |t_gt - t_est - offset| of a match, s (default 0.02)\n"
         "  --offset S                    added to estimate timestamps before matching (default 0)\n"
         "  --rpe-distances a,b,c         RPE sub-trajectory lengths in m (default 10,20,30,40,50 % of length)\n"
         "  --gt-format F, --est-format F force tum|euroc|kitti instead of detecting\n"
         "  --json OUT                    write the results as one JSON object\n"
         "  --plot OUT.png                write top view + error-over-time figure\n"
         "  -h, --help                    this text\n"
         "Exit codes: 0 ok, 1 output not writable, 2 bad arguments, 3 unreadable/invalid input,\n"
         "4 too few matches.\n";
}

EvalOptions parse_eval_options(const std::vector<std::string>& args) {
  EvalOptions o;
  for (std::size_t i = 0; i < args.size(); ++i) {
    std::string option = args[i];
    std::string value;
    bool has_value = false;
    if (option == "-h" || option == "--help") {
      o.help = true;
      continue;
    }
    if (option.rfind("--", 0) != 0) {
      throw UsageError("unexpected argument '" + option + "' (options start with --)");
    }
    const std::size_t eq = option.find('=');
    if (eq != std::string::npos) {
      value = option.substr(eq + 1);
      option = option.substr(0, eq);
      has_value = true;
    }
    const auto take = [&]() -> std::string {
      if (has_value) {
        return value;
      }
      if (i + 1 >= args.size()) {
        throw UsageError(option + ": missing value");
      }
      return args[++i];
    };
    if (option == "--gt") {
      o.gt_path = take();
    } else if (option == "--est") {
      o.est_path = take();
    } else if (option == "--gt-format") {
      o.gt_format = parse_format(option, take());
    } else if (option == "--est-format") {
      o.est_format = parse_format(option, take());
    } else if (option == "--align") {
      const std::string v = take();
      const auto a = core::alignment_type_from_string(v);
      if (!a) {
        throw UsageError("--align: expected posyaw, se3, sim3 or none, got '" + v + "'");
      }
      o.alignment = *a;
    } else if (option == "--align-frames") {
      o.align_frames = parse_count(option, take());
    } else if (option == "--tolerance") {
      o.tolerance_s = parse_double(option, take());
      if (!(o.tolerance_s > 0.0) || !(o.tolerance_s <= core::kMaxToleranceS)) {
        throw UsageError("--tolerance: expected seconds in (0, " + std::to_string(core::kMaxToleranceS) + "]");
      }
    } else if (option == "--offset") {
      o.offset_s = parse_double(option, take());
      if (!(std::abs(o.offset_s) <= core::kMaxOffsetS)) {
        throw UsageError("--offset: expected seconds within +-" + std::to_string(core::kMaxOffsetS));
      }
    } else if (option == "--rpe-distances") {
      const std::string v = take();
      o.rpe_distances_m.clear();
      std::size_t start = 0;
      while (start <= v.size()) {
        const std::size_t comma = std::min(v.find(',', start), v.size());
        const double d = parse_double(option, std::string_view(v).substr(start, comma - start));
        if (!(d > 0.0)) {
          throw UsageError("--rpe-distances: expected positive distances in metres, got " + std::to_string(d));
        }
        o.rpe_distances_m.push_back(d);
        start = comma + 1;
      }
    } else if (option == "--json") {
      o.json_path = take();
    } else if (option == "--plot") {
      o.plot_path = take();
    } else {
      throw UsageError("unknown option '" + option + "'");
    }
  }
  if (!o.help && (o.gt_path.empty() || o.est_path.empty())) {
    throw UsageError("--gt FILE and --est FILE are required");
  }
  return o;
}

}  // namespace vio::tools
