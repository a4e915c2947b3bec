#pragma once
// The one error type of the EuRoC/ASL format layer. Its message always names the file (and, for
// CSV rows, the 1-based line number) and what was expected there, so a user can fix a recording
// without reading code. Thrown only by the offline (non-real-time) format layer; the hal adapters
// turn it into an IoStatus plus a stored message.
#include <stdexcept>
#include <string>

namespace vio::drivers {

class EurocFormatError : public std::runtime_error {
 public:
  explicit EurocFormatError(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace vio::drivers
