#pragma once
// Private helpers shared by the readers: load YAML text, look keys up, read typed values, and turn
// every failure (including yaml-cpp's own exceptions) into a ConfigError naming file, key and line.
#include <array>
#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Geometry>
#include <yaml-cpp/yaml.h>

#include "vio/core/camera/camera_calibration.hpp"
#include "vio/firmware/config_error.hpp"

namespace vio::firmware::detail {

// Calibration files are a few kB; anything above this is not one (and bounds parser work).
inline constexpr std::size_t kMaxYamlBytes = 1u << 20;
// Rotation blocks whose max |R^T R - I| is at most this are projected onto SO(3) (nearest rotation,
// SVD); printed matrices carry rounding of 1e-12 (Kalibr, EuRoC) to ~1e-5 (5-decimal hand copies).
// A larger error (0.06 deg and up) means a wrong matrix, not rounding: rejected.
inline constexpr double kOrthonormalTolerance = 1e-3;
// The bottom row of a homogeneous transform must be [0 0 0 1] to this.
inline constexpr double kBottomRowTolerance = 1e-9;

// Whole file as text; ConfigError naming the file when it cannot be read.
std::string read_text_file(const std::filesystem::path& file);

std::string join_key(const std::string& path, std::string_view key);
std::string join_index(const std::string& path, std::size_t index);

class YamlReader {
 public:
  explicit YamlReader(std::string file) : file_(std::move(file)) {}

  const std::string& file() const { return file_; }

  // Parses text; the root must be a mapping. yaml-cpp errors become ConfigError.
  YAML::Node load(std::string_view text) const;

  [[noreturn]] void fail(const std::string& key_path, const YAML::Node& near, const std::string& message) const;

  bool is_map(const YAML::Node& n) const;
  // Value of `key` in map `map` (found at map_path). Missing + required -> ConfigError; missing and
  // optional -> an undefined node (check with IsDefined()). Duplicate keys -> ConfigError.
  YAML::Node child(const YAML::Node& map, const std::string& map_path, std::string_view key,
                   bool required) const;

  double number(const YAML::Node& n, const std::string& path) const;  // finite
  std::vector<double> numbers(const YAML::Node& n, const std::string& path, std::size_t count,
                              std::string_view layout) const;
  // A list of numbers of any length up to max_count.
  std::vector<double> number_list(const YAML::Node& n, const std::string& path, std::size_t max_count) const;
  std::string string(const YAML::Node& n, const std::string& path) const;
  // Kalibr style: a list of 4 rows of 4 numbers.
  Eigen::Matrix4d matrix4_rows(const YAML::Node& n, const std::string& path) const;
  // OpenCV / EuRoC style: {rows: 4, cols: 4, data: [16 numbers, row-major]}.
  Eigen::Matrix4d matrix4_rows_cols_data(const YAML::Node& n, const std::string& path) const;
  // Validates a homogeneous rigid transform (see the tolerances above) and re-orthonormalises R.
  Eigen::Isometry3d rigid_transform(const Eigen::Matrix4d& T, const std::string& path, const YAML::Node& near) const;

  // Shared camera fields. `intrinsics` [fu fv pu pv] with fu, fv > 0; `resolution` [w h] positive ints.
  void read_pinhole_intrinsics(const YAML::Node& n, const std::string& path, core::CameraCalibration& c) const;
  void read_resolution(const YAML::Node& n, const std::string& path, core::CameraCalibration& c) const;
  // Distortion model name -> CameraModelType; `accepted` lists the names for the message.
  core::CameraModelType distortion_model(const YAML::Node& n, const std::string& path,
                                         std::string_view accepted) const;
  // Coefficients for that model: 4 for radtan/equidistant, none (empty list or all zeros) for none.
  void read_distortion_coeffs(const YAML::Node& n, const std::string& path, core::CameraCalibration& c) const;

 private:
  std::string file_;
};

}  // namespace vio::firmware::detail
