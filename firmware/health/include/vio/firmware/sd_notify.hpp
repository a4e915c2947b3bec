#pragma once
// SdNotify: the systemd service notification protocol, spoken directly (no libsystemd): each
// message is one datagram of newline-separated KEY=VALUE assignments ("READY=1", "WATCHDOG=1",
// "STOPPING=1", "STATUS=...") sent on an AF_UNIX SOCK_DGRAM socket to the path in $NOTIFY_SOCKET.
// A path starting with '@' names a Linux abstract socket (the '@' stands for the leading NUL byte).
// Reference: sd_notify(3) and systemd's "Notification protocol" (systemd.io/NOTIFY), which describe
// exactly this and encourage reimplementing it.
//
// Not for real-time threads: sendto() is a system call. The health (main) thread uses it.
#include <cstdint>
#include <string>
#include <string_view>

namespace vio::firmware {

class SdNotify {
 public:
  SdNotify() = default;  // disabled
  // socket_path: as $NOTIFY_SOCKET holds it; empty = disabled (not run by systemd).
  explicit SdNotify(std::string socket_path);
  ~SdNotify();
  SdNotify(SdNotify&& other) noexcept;
  SdNotify& operator=(SdNotify&& other) noexcept;
  SdNotify(const SdNotify&) = delete;
  SdNotify& operator=(const SdNotify&) = delete;

  // From $NOTIFY_SOCKET (disabled when unset or empty).
  static SdNotify from_environment();
  // $WATCHDOG_USEC in microseconds when systemd asked this process for keep-alive pings (and
  // $WATCHDOG_PID, if set, is this process); 0 = no watchdog. A malformed value counts as none.
  static std::int64_t watchdog_usec_from_environment();

  bool enabled() const noexcept { return !path_.empty(); }
  const std::string& socket_path() const noexcept { return path_; }

  // Sends one message. Returns an empty string, or why it failed (also when disabled: then the
  // message is "not running under systemd"; callers usually check enabled() first).
  std::string send(std::string_view message) const;

 private:
  std::string path_;
  int fd_ = -1;
};

}  // namespace vio::firmware
