#include "vio/tools/eval/eval_run.hpp"

#include <exception>
#include <fstream>
#include <optional>
#include <ostream>
#include <stdexcept>

#include "vio/core/trajectory/alignment.hpp"
#include "vio/core/trajectory/association.hpp"
#include "vio/core/trajectory/trajectory_io.hpp"
#include "vio/core/trajectory/trajectory_metrics.hpp"
#include "vio/tools/eval/eval_options.hpp"
#include "vio/tools/eval/eval_report.hpp"
#include "vio/tools/eval/trajectory_plot.hpp"

namespace vio::tools {

namespace {

// Fewest matches any alignment (and a meaningful ATE) can use: Umeyama needs 3 non-collinear points.
constexpr std::size_t kMinMatches = 3;

struct Loaded {
  core::Trajectory trajectory;
  core::TrajectoryFormat format;
};

Loaded load(const std::string& path, std::optional<core::TrajectoryFormat> format) {
  Loaded l{};
  l.trajectory = core::read_trajectory(path, format, &l.format);
  return l;
}

}  // namespace

int run_eval(const std::vector<std::string>& args, std::ostream& out, std::ostream& err) {
  EvalOptions options;
  try {
    options = parse_eval_options(args);
  } catch (const UsageError& e) {
    err << "vio-eval: " << e.what() << "\n\n" << usage_text();
    return kExitBadArguments;
  }
  if (options.help) {
    out << usage_text();
    return kExitOk;
  }

  EvalResult r;
  r.gt_path = options.gt_path;
  r.est_path = options.est_path;
  r.tolerance_s = options.tolerance_s;
  r.offset_s = options.offset_s;
  r.alignment = options.alignment;
  r.align_frames = options.align_frames;

  core::Trajectory gt;
  core::Trajectory est;
  try {
    Loaded g = load(options.gt_path, options.gt_format);
    Loaded e = load(options.est_path, options.est_format);
    gt = std::move(g.trajectory);
    est = std::move(e.trajectory);
    r.gt_format = g.format;
    r.est_format = e.format;
  } catch (const core::TrajectoryError& e) {
    err << "vio-eval: " << e.what() << '\n';
    return kExitBadInput;
  }
  r.gt_poses = gt.size();
  r.est_poses = est.size();
  r.warnings = gt.warnings;
  r.warnings.insert(r.warnings.end(), est.warnings.begin(), est.warnings.end());

  std::vector<core::PoseMatch> matches;
  try {
    matches = core::associate(gt, est, {options.tolerance_s, options.offset_s});
  } catch (const std::invalid_argument& e) {
    err << "vio-eval: " << options.gt_path << " vs " << options.est_path << ": " << e.what() << '\n';
    return kExitBadInput;
  }
  if (!gt.has_timestamps && gt.size() != est.size()) {
    r.warnings.push_back("KITTI files differ in length (" + std::to_string(gt.size()) + " vs " +
                         std::to_string(est.size()) + " poses); matched the first " + std::to_string(matches.size()));
  }
  if (matches.size() < kMinMatches) {
    err << "vio-eval: only " << matches.size() << " of " << est.size() << " estimated poses in " << options.est_path
        << " match a ground-truth pose in " << options.gt_path << " within " << options.tolerance_s
        << " s (offset " << options.offset_s << " s); need at least " << kMinMatches
        << ". Check the time base of both files, --offset and --tolerance.\n";
    return kExitTooFewMatches;
  }
  r.matched = core::select_matches(gt, est, matches);

  try {
    r.T_gt_est = core::align_trajectories(r.matched, {options.alignment, options.align_frames});
  } catch (const std::invalid_argument& e) {
    err << "vio-eval: " << e.what() << " (" << r.matched.size() << " matched poses)\n";
    return kExitTooFewMatches;
  }
  r.length_m = core::trajectory_length_m(r.matched.gt);
  r.ate = core::compute_absolute_errors(r.matched, r.T_gt_est);
  const std::vector<double> distances =
      options.rpe_distances_m.empty() ? core::default_rpe_distances_m(r.length_m) : options.rpe_distances_m;
  for (double d : distances) {
    r.rpe.push_back(core::compute_relative_errors(r.matched, d, r.T_gt_est.scale));
  }

  print_table(out, r);

  int code = kExitOk;
  if (!options.json_path.empty()) {
    std::ofstream json(options.json_path, std::ios::binary);
    if (json) {
      write_json(json, r);
      json.flush();
    }
    if (!json) {
      err << "vio-eval: " << options.json_path << ": cannot write the JSON result\n";
      code = kExitOutputFailed;
    }
  }
  if (!options.plot_path.empty()) {
    try {
      write_trajectory_plot(options.plot_path, r);
    } catch (const std::exception& e) {
      err << "vio-eval: " << e.what() << '\n';
      code = kExitOutputFailed;
    }
  }
  return code;
}

}  // namespace vio::tools
