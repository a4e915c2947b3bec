#pragma once
// The one error type of the calibration/config readers. Every message names the file, the key path
// (e.g. "cam0.intrinsics") and, when the YAML parser knows it, the line; then what was expected.
//
// Rules shared by all readers:
//  * Numbers must be finite; a key given twice is an error. Unknown keys are ignored by the
//    calibration readers (Kalibr and EuRoC files carry keys of other tools) but are an error in the
//    board configuration (firmware_config.hpp), where a typo must not pass silently.
//  * 4x4 transforms: bottom row [0 0 0 1] (to 1e-9) and a rotation block with det > 0 and
//    max |R^T R - I| <= 1e-3. Within that tolerance the block is replaced by the nearest rotation
//    (SVD, R = U V^T): printed files carry 1e-12 (Kalibr, EuRoC) to ~1e-5 (hand copies rounded to
//    5 decimals) of rounding, which must not leak into the estimator as a non-rotation. Beyond it
//    (0.06 deg and up) the matrix is wrong, not rounded, and is rejected.
//  * Input larger than 1 MiB is rejected before parsing; yaml-cpp's own errors (syntax, nesting
//    depth guard) become ConfigError too, so callers need to catch only this type.
#include <stdexcept>
#include <string>

namespace vio::firmware {

class ConfigError : public std::runtime_error {
 public:
  // line is 1-based; 0 when unknown.
  ConfigError(std::string file, std::string key_path, int line, std::string message);

  const std::string& file() const { return file_; }
  const std::string& key_path() const { return key_path_; }
  int line() const { return line_; }
  const std::string& message() const { return message_; }

 private:
  std::string file_;
  std::string key_path_;
  int line_;
  std::string message_;
};

}  // namespace vio::firmware
