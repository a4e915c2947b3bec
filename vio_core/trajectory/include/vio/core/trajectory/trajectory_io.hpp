#pragma once
// Reading and writing the three trajectory formats the field exchanges:
//  TUM    "t x y z qx qy qz qw"  (t in s, quaternion x y z w; whitespace or comma separated, '#' comments)
//  EuRoC  state_groundtruth_estimate0/data.csv: "t_ns, p_x, p_y, p_z, q_w, q_x, q_y, q_z[, v..., b_w..., b_a...]"
//         (note: w FIRST, timestamps integer ns)
//  KITTI  12 numbers per line, the 3x4 row-major [R|t] of T_w_b, no timestamps (pose index instead).
// Parsing never crashes on bad input: it throws TrajectoryError naming file, line and what was expected.

#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

#include "vio/core/trajectory/trajectory.hpp"

namespace vio::core {

enum class TrajectoryFormat { kTum, kEuroc, kKitti };

std::string_view to_string(TrajectoryFormat format);
// Accepts "tum", "euroc", "kitti" (case-sensitive); nullopt otherwise.
std::optional<TrajectoryFormat> trajectory_format_from_string(std::string_view name);

// The error of a reader: what() is "<file>: line <n>: <what was expected>" (line 0: the file as a whole).
class TrajectoryError : public std::runtime_error {
 public:
  TrajectoryError(std::string file, std::size_t line, const std::string& message);
  const std::string& file() const { return file_; }
  std::size_t line() const { return line_; }

 private:
  std::string file_;
  std::size_t line_;
};

// Largest accepted |timestamp| (4.5e9 s, year 2112): leaves int64 ns headroom for association offsets.
inline constexpr int64_t kMaxAbsTimestampNs = 4'500'000'000'000'000'000;
// Largest accepted |‖q‖ - 1| of a stored quaternion before normalisation (files carry ~6 decimals).
inline constexpr double kQuaternionNormTolerance = 1e-2;
// Largest accepted max-abs entry of RᵀR - I for a KITTI rotation before projection onto SO(3).
inline constexpr double kRotationOrthonormalityTolerance = 1e-2;

// Guesses the format from the content (EuRoC header names, ns integer stamps, 12-number rows) and,
// when the content is ambiguous, from the extension (.csv -> EuRoC). `name` is used in messages only.
TrajectoryFormat detect_trajectory_format(std::string_view text, std::string_view name);

// Parses `text` (the content of file `name`). Rules for all formats: blank lines and lines starting
// with '#' are skipped; every data line must have the same number of fields as the first; timestamps
// must not decrease (an exact duplicate is dropped with a warning, the first pose kept); quaternions are
// normalised, and rejected if their norm is off by more than kQuaternionNormTolerance.
Trajectory parse_trajectory(std::string_view text, std::string_view name,
                            std::optional<TrajectoryFormat> format = std::nullopt);

// Reads a file; throws TrajectoryError if it cannot be opened or is invalid. If `format_used` is
// given it receives the format that was forced or detected.
Trajectory read_trajectory(const std::filesystem::path& path,
                           std::optional<TrajectoryFormat> format = std::nullopt,
                           TrajectoryFormat* format_used = nullptr);

// Writers: full double precision (round-trips exactly for TUM/EuRoC positions and quaternions).
void write_trajectory(std::ostream& out, const Trajectory& trajectory, TrajectoryFormat format);
// Throws TrajectoryError (line 0) if the file cannot be written.
void write_trajectory(const std::filesystem::path& path, const Trajectory& trajectory,
                      TrajectoryFormat format);

}  // namespace vio::core
