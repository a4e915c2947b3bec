// SdNotify speaks systemd's notification protocol to a real AF_UNIX datagram socket (a file path and
// an abstract name), and SystemdWatchdog pings only while every pipeline thread makes progress.
#include "vio/firmware/sd_notify.hpp"
#include "vio/firmware/systemd_watchdog.hpp"

#include <gtest/gtest.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

using vio::firmware::SdNotify;
using vio::firmware::SystemdWatchdog;
using vio::firmware::ThreadProgress;

namespace {

// What systemd does: a bound datagram socket that receives the notifications.
class Receiver {
 public:
  // name "@..." binds an abstract socket; otherwise a file path.
  explicit Receiver(std::string name) : name_(std::move(name)) {
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::memcpy(addr.sun_path, name_.data(), name_.size());
    if (name_[0] == '@') addr.sun_path[0] = '\0';
    const auto len = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + name_.size() + (name_[0] == '@' ? 0 : 1));
    if (name_[0] != '@') ::unlink(name_.c_str());
    bound_ = ::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), len) == 0;
  }
  ~Receiver() {
    ::close(fd_);
    if (name_[0] != '@') ::unlink(name_.c_str());
  }
  Receiver(const Receiver&) = delete;
  Receiver& operator=(const Receiver&) = delete;
  bool bound() const { return bound_; }
  // The next datagram, or "" after timeout_ms.
  std::string receive(int timeout_ms = 1000) {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, timeout_ms) != 1) return "";
    char buf[4096];
    const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
    return n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : std::string();
  }

 private:
  std::string name_;
  int fd_ = -1;
  bool bound_ = false;
};

std::string unique(const std::string& stem) { return stem + std::to_string(::getpid()); }

}  // namespace

TEST(SdNotify, SendsDatagramsToAPathSocket) {
  const std::string path = "/tmp/" + unique("vio_sd_notify_test_");
  Receiver systemd(path);
  ASSERT_TRUE(systemd.bound());
  const SdNotify n(path);
  ASSERT_TRUE(n.enabled());
  EXPECT_EQ(n.send("READY=1\nSTATUS=replaying"), "");
  EXPECT_EQ(systemd.receive(), "READY=1\nSTATUS=replaying");
  EXPECT_EQ(n.send("STOPPING=1"), "");
  EXPECT_EQ(systemd.receive(), "STOPPING=1");
}

TEST(SdNotify, SendsDatagramsToAnAbstractSocket) {
  const std::string name = "@" + unique("vio/sd_notify_test/");
  Receiver systemd(name);
  ASSERT_TRUE(systemd.bound());
  const SdNotify n(name);
  EXPECT_EQ(n.send("WATCHDOG=1"), "");
  EXPECT_EQ(systemd.receive(), "WATCHDOG=1");
}

TEST(SdNotify, DisabledOrBrokenSocketsSaySo) {
  const SdNotify off;
  EXPECT_FALSE(off.enabled());
  EXPECT_NE(off.send("READY=1").find("not running under systemd"), std::string::npos);
  const SdNotify nobody("/tmp/" + unique("vio_sd_notify_nobody_"));
  EXPECT_NE(nobody.send("READY=1").find("sendto"), std::string::npos);  // ENOENT / ECONNREFUSED
  const SdNotify vsock("vsock:2:1234");
  EXPECT_NE(vsock.send("READY=1").find("unsupported NOTIFY_SOCKET"), std::string::npos);
}

TEST(SdNotify, ReadsTheEnvironmentLikeSdWatchdogEnabled) {
  ::setenv("NOTIFY_SOCKET", "@x", 1);
  EXPECT_EQ(SdNotify::from_environment().socket_path(), "@x");
  ::unsetenv("NOTIFY_SOCKET");
  EXPECT_FALSE(SdNotify::from_environment().enabled());

  ::unsetenv("WATCHDOG_PID");
  ::setenv("WATCHDOG_USEC", "2000000", 1);
  EXPECT_EQ(SdNotify::watchdog_usec_from_environment(), 2'000'000);
  ::setenv("WATCHDOG_PID", std::to_string(::getpid()).c_str(), 1);
  EXPECT_EQ(SdNotify::watchdog_usec_from_environment(), 2'000'000);
  ::setenv("WATCHDOG_PID", std::to_string(::getpid() + 1).c_str(), 1);  // meant for another process
  EXPECT_EQ(SdNotify::watchdog_usec_from_environment(), 0);
  ::unsetenv("WATCHDOG_PID");
  ::setenv("WATCHDOG_USEC", "2s", 1);
  EXPECT_EQ(SdNotify::watchdog_usec_from_environment(), 0);
  ::unsetenv("WATCHDOG_USEC");
  EXPECT_EQ(SdNotify::watchdog_usec_from_environment(), 0);
}

TEST(SystemdWatchdog, PingsAtHalfTheIntervalOnlyWhileEveryThreadProgresses) {
  const std::string path = "/tmp/" + unique("vio_sd_watchdog_test_");
  Receiver systemd(path);
  ASSERT_TRUE(systemd.bound());
  const SdNotify n(path);
  SystemdWatchdog w(n, 1'000'000);  // WatchdogSec=1s
  ASSERT_TRUE(w.enabled());
  EXPECT_EQ(w.period_ns(), 500'000'000);
  constexpr std::int64_t ms = 1'000'000;
  std::vector<ThreadProgress> t{{"vio-imu", 10, false}, {"vio-estimator", 5, false}};

  EXPECT_EQ(w.tick(0, t, "s"), SystemdWatchdog::Tick::not_due);  // baseline
  t[0].loops = 20;
  t[1].loops = 6;
  EXPECT_EQ(w.tick(499 * ms, t, "s"), SystemdWatchdog::Tick::not_due);
  EXPECT_EQ(systemd.receive(50), "");
  EXPECT_EQ(w.tick(500 * ms, t, "42 poses"), SystemdWatchdog::Tick::pinged);
  EXPECT_EQ(systemd.receive(), "WATCHDOG=1\nSTATUS=42 poses");

  // The estimator hangs: no ping, a STATUS naming it instead.
  t[0].loops = 30;
  EXPECT_EQ(w.tick(1000 * ms, t, "s"), SystemdWatchdog::Tick::withheld);
  EXPECT_EQ(systemd.receive(), "STATUS=stalled: no progress on vio-estimator (watchdog ping withheld)");
  EXPECT_EQ(w.stalled(), "vio-estimator");

  // It moves again: pings resume. A thread that left its loop (its source ended) is no stall.
  t[0].loops = 40;
  t[1].loops = 7;
  EXPECT_EQ(w.tick(1500 * ms, t, ""), SystemdWatchdog::Tick::pinged);
  EXPECT_EQ(systemd.receive(), "WATCHDOG=1");
  t[0].loops = 50;
  t[1].exited = true;
  EXPECT_EQ(w.tick(2000 * ms, t, ""), SystemdWatchdog::Tick::pinged);
  EXPECT_EQ(systemd.receive(), "WATCHDOG=1");
  EXPECT_EQ(w.pings(), 3u);
  EXPECT_EQ(w.withheld(), 1u);
}

TEST(SystemdWatchdog, DoesNothingWithoutAWatchdog) {
  const SdNotify n("/tmp/unused");
  SystemdWatchdog w(n, 0);
  EXPECT_FALSE(w.enabled());
  EXPECT_EQ(w.tick(0, {}, ""), SystemdWatchdog::Tick::not_due);
  EXPECT_EQ(w.tick(10'000'000'000, {}, ""), SystemdWatchdog::Tick::not_due);
}
