#include "vio/firmware/sd_notify.hpp"

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <utility>

namespace vio::firmware {

SdNotify::SdNotify(std::string socket_path) : path_(std::move(socket_path)) {
  if (path_.empty()) return;
  fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
}

SdNotify::~SdNotify() {
  if (fd_ >= 0) ::close(fd_);
}

SdNotify::SdNotify(SdNotify&& other) noexcept : path_(std::move(other.path_)), fd_(std::exchange(other.fd_, -1)) {
  other.path_.clear();
}

SdNotify& SdNotify::operator=(SdNotify&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    path_ = std::move(other.path_);
    other.path_.clear();
    fd_ = std::exchange(other.fd_, -1);
  }
  return *this;
}

SdNotify SdNotify::from_environment() {
  const char* p = std::getenv("NOTIFY_SOCKET");
  return SdNotify(p != nullptr ? std::string(p) : std::string());
}

std::int64_t SdNotify::watchdog_usec_from_environment() {
  const char* pid = std::getenv("WATCHDOG_PID");
  if (pid != nullptr && *pid != '\0') {
    long long v = 0;
    const char* end = pid + std::strlen(pid);
    const auto r = std::from_chars(pid, end, v);
    if (r.ec != std::errc() || r.ptr != end || v != static_cast<long long>(::getpid())) return 0;  // meant for another process
  }
  const char* usec = std::getenv("WATCHDOG_USEC");
  if (usec == nullptr || *usec == '\0') return 0;
  long long v = 0;
  const char* end = usec + std::strlen(usec);
  const auto r = std::from_chars(usec, end, v);
  if (r.ec != std::errc() || r.ptr != end || v <= 0) return 0;
  return static_cast<std::int64_t>(v);
}

std::string SdNotify::send(std::string_view message) const {
  if (path_.empty()) return "not running under systemd (NOTIFY_SOCKET unset)";
  if (fd_ < 0) return "cannot create an AF_UNIX datagram socket";
  // Only absolute paths and abstract names are valid ($NOTIFY_SOCKET may also be vsock:..., which a
  // board never uses; refuse it clearly).
  if (path_[0] != '/' && path_[0] != '@') return "unsupported NOTIFY_SOCKET '" + path_ + "' (expected /path or @abstract)";
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (path_.size() >= sizeof addr.sun_path) return "NOTIFY_SOCKET path too long";
  std::memcpy(addr.sun_path, path_.data(), path_.size());
  if (path_[0] == '@') addr.sun_path[0] = '\0';
  // Abstract names are not NUL-terminated: the address length says where they end.
  const auto len = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + path_.size() + (path_[0] == '@' ? 0 : 1));
  const ssize_t n = ::sendto(fd_, message.data(), message.size(), MSG_NOSIGNAL, reinterpret_cast<const sockaddr*>(&addr), len);
  if (n < 0) return std::string("sendto ") + path_ + ": " + std::strerror(errno);
  if (static_cast<std::size_t>(n) != message.size()) return "short datagram to " + path_;
  return {};
}

}  // namespace vio::firmware
