#pragma once
// Test support for the tests that run vio-firmware as a child process (firmware_process_test,
// sensor_recorder_test, the guest's firmware_live_hil_test): a scratch folder, a stand-in for
// systemd's notify socket, spawning with a chosen environment and output files, waiting with a
// timeout, and reading back what the child wrote (files, numbers from the stats JSON).
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <stdlib.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace vio::test {

inline std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The value of "key": <number> in a stats JSON, or -1.
inline double json_number(const std::string& json, const std::string& key) {
  std::smatch m;
  if (!std::regex_search(json, m, std::regex("\"" + key + "\": ([0-9.eE+-]+)"))) return -1.0;
  return std::stod(m[1].str());
}

// A fresh folder under /tmp, removed with everything in it at the end of the scope.
class ScratchDir {
 public:
  explicit ScratchDir(const std::string& prefix = "vio_test") {
    std::string tmpl = "/tmp/" + prefix + "_XXXXXX";
    const char* made = ::mkdtemp(tmpl.data());
    dir_ = made != nullptr ? std::filesystem::path(made) : std::filesystem::path("/tmp");
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const std::filesystem::path& path() const { return dir_; }
  std::filesystem::path operator/(const std::string& name) const { return dir_ / name; }

 private:
  std::filesystem::path dir_;
};

// An abstract datagram socket in the role of systemd's notify socket (NOTIFY_SOCKET=name()).
class NotifySocket {
 public:
  explicit NotifySocket(const std::string& tag) : name_("@vio/" + tag + "/" + std::to_string(::getpid())) {
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::memcpy(addr.sun_path, name_.data(), std::min(name_.size(), sizeof addr.sun_path));
    addr.sun_path[0] = '\0';
    const auto len = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + name_.size());
    bound_ = ::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), len) == 0;
  }
  ~NotifySocket() { ::close(fd_); }
  NotifySocket(const NotifySocket&) = delete;
  NotifySocket& operator=(const NotifySocket&) = delete;
  const std::string& name() const { return name_; }
  bool bound() const { return bound_; }

  // Every message already queued (waiting up to timeout_ms for the first), appended to log.
  void drain(std::vector<std::string>& log, int timeout_ms) {
    for (int wait = timeout_ms;; wait = 0) {
      if (!receive(log, wait)) return;
    }
  }
  // Messages until one contains `what` (returned) or timeout_ms passed ("" then); each is appended
  // to log.
  std::string wait_for(const std::string& what, int timeout_ms, std::vector<std::string>& log) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    for (auto now = std::chrono::steady_clock::now(); now < end; now = std::chrono::steady_clock::now()) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - now).count();
      if (receive(log, static_cast<int>(std::max<long long>(1, left))) && log.back().find(what) != std::string::npos) {
        return log.back();
      }
    }
    return "";
  }
  std::string wait_for(const std::string& what, int timeout_ms) {
    std::vector<std::string> log;
    return wait_for(what, timeout_ms, log);
  }

 private:
  bool receive(std::vector<std::string>& log, int timeout_ms) {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, timeout_ms) != 1) return false;
    char buf[4096];
    const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
    if (n <= 0) return false;
    log.emplace_back(buf, static_cast<std::size_t>(n));
    return true;
  }

  std::string name_;
  int fd_ = -1;
  bool bound_ = false;
};

struct SpawnOptions {
  std::vector<std::string> extra_env;    // NAME=value, before the inherited environment
  std::filesystem::path stdout_file;     // empty: /dev/null
  std::filesystem::path stderr_file;     // empty: with stdout
  bool inherit_systemd_env = false;      // pass on the test's own NOTIFY_SOCKET / WATCHDOG_*
};

// Starts binary with args; the pid, or -1.
inline pid_t spawn(const std::filesystem::path& binary, const std::vector<std::string>& args, const SpawnOptions& o = {}) {
  std::vector<std::string> argv_s{binary.string()};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::vector<std::string> env_s(o.extra_env);
  for (char** e = environ; *e != nullptr; ++e) {
    const std::string kv = *e;
    if (!o.inherit_systemd_env && (kv.rfind("NOTIFY_SOCKET=", 0) == 0 || kv.rfind("WATCHDOG_", 0) == 0)) continue;
    env_s.push_back(kv);
  }
  std::vector<char*> envp;
  for (auto& e : env_s) envp.push_back(e.data());
  envp.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  const std::string out = o.stdout_file.empty() ? std::string("/dev/null") : o.stdout_file.string();
  posix_spawn_file_actions_addopen(&fa, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (o.stderr_file.empty()) {
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
  } else {
    posix_spawn_file_actions_addopen(&fa, 2, o.stderr_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  }
  pid_t pid = -1;
  if (posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), envp.data()) != 0) pid = -1;
  posix_spawn_file_actions_destroy(&fa);
  return pid;
}

// Exit status after waiting up to timeout_ms; -1 if it did not exit (it is then killed), -2 if it
// died by a signal.
inline int wait_exit(pid_t pid, int timeout_ms) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  int status = 0;
  while (std::chrono::steady_clock::now() < end) {
    if (::waitpid(pid, &status, WNOHANG) == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : -2;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ::kill(pid, SIGKILL);
  (void)::waitpid(pid, &status, 0);
  return -1;
}

}  // namespace vio::test
