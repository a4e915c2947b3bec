#pragma once
// The result of one vio-eval run and its two renderings: a table for people, JSON for scripts.

#include <cstddef>
#include <iosfwd>
#include <string>
#include <vector>

#include "vio/core/trajectory/alignment.hpp"
#include "vio/core/trajectory/association.hpp"
#include "vio/core/trajectory/trajectory_io.hpp"
#include "vio/core/trajectory/trajectory_metrics.hpp"

namespace vio::tools {

struct EvalResult {
  std::string gt_path;
  std::string est_path;
  core::TrajectoryFormat gt_format = core::TrajectoryFormat::kTum;
  core::TrajectoryFormat est_format = core::TrajectoryFormat::kTum;
  std::size_t gt_poses = 0;
  std::size_t est_poses = 0;
  double tolerance_s = 0.0;
  double offset_s = 0.0;
  core::AlignmentType alignment = core::AlignmentType::kPosYaw;
  std::size_t align_frames = 0;
  core::Similarity3 T_gt_est;
  core::MatchedTrajectories matched;  // est part unaligned
  double length_m = 0.0;
  core::AbsoluteErrors ate;
  std::vector<core::RelativeErrors> rpe;
  std::vector<std::string> warnings;
};

void print_table(std::ostream& out, const EvalResult& result);
// One JSON object; keys documented in tools/eval/README.md.
void write_json(std::ostream& out, const EvalResult& result);

}  // namespace vio::tools
