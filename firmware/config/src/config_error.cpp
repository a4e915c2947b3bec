#include "vio/firmware/config_error.hpp"

#include <utility>

namespace vio::firmware {
namespace {

std::string format(const std::string& file, const std::string& key, int line, const std::string& message) {
  // Built with append() only: GCC 12 warns falsely (-Wrestrict) on operator+ chains of temporaries.
  std::string s = file.empty() ? std::string("<input>") : file;
  if (line > 0) s.append(":").append(std::to_string(line));
  s.append(": ");
  if (!key.empty()) s.append("'").append(key).append("': ");
  s.append(message);
  return s;
}

}  // namespace

ConfigError::ConfigError(std::string file, std::string key_path, int line, std::string message)
    : std::runtime_error(format(file, key_path, line, message)),
      file_(std::move(file)),
      key_path_(std::move(key_path)),
      line_(line),
      message_(std::move(message)) {}

}  // namespace vio::firmware
