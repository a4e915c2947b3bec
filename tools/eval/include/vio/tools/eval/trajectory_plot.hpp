#pragma once
// The --plot figure: top view (x-y) of ground truth and aligned estimate, and below it the ATE
// translation error over time. Drawn with OpenCV imgproc, written with imgcodecs.

#include <string>

#include "vio/tools/eval/eval_report.hpp"

namespace vio::tools {

// Throws std::runtime_error naming the file if it cannot be written.
void write_trajectory_plot(const std::string& png_path, const EvalResult& result);

}  // namespace vio::tools
