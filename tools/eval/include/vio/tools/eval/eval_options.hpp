#pragma once
// Command line of vio-eval (see print_usage for the full text).

#include <cstddef>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "vio/core/trajectory/alignment.hpp"
#include "vio/core/trajectory/trajectory_io.hpp"

namespace vio::tools {

struct EvalOptions {
  std::string gt_path;
  std::string est_path;
  std::optional<core::TrajectoryFormat> gt_format;   // nullopt: detect
  std::optional<core::TrajectoryFormat> est_format;  // nullopt: detect
  core::AlignmentType alignment = core::AlignmentType::kPosYaw;
  std::size_t align_frames = 0;  // 0: all matched poses
  double tolerance_s = 0.02;
  double offset_s = 0.0;
  std::vector<double> rpe_distances_m;  // empty: 10..50 % of the length
  std::string json_path;
  std::string plot_path;
  bool help = false;
};

// A malformed command line; what() says which option and what was expected.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// args excludes the program name. Throws UsageError.
EvalOptions parse_eval_options(const std::vector<std::string>& args);

std::string usage_text();

}  // namespace vio::tools
