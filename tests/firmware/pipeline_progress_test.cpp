// SensorPipeline::progress() as the systemd watchdog reads it: a thread stuck inside the estimator
// stops its loop counter while the readers' counters go on, so SystemdWatchdog withholds the ping
// and names the thread; once the sources end every thread reports that it left its loop.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <atomic>
#include <cstddef>
#include <cstring>
#include <string>

#include "vio/drivers/fake_camera.hpp"
#include "vio/drivers/fake_imu.hpp"
#include "vio/firmware/sd_notify.hpp"
#include "vio/firmware/sensor_pipeline.hpp"
#include "vio/firmware/systemd_watchdog.hpp"
#include "vio/hal/clock.hpp"
#include "vio/rt/clock.hpp"

namespace {

class MonotonicTestClock final : public vio::hal::Clock {
 public:
  std::int64_t now_ns() const override { return vio::rt::monotonic_now_ns(); }
  void sleep_until_ns(std::int64_t t_ns) override { vio::rt::sleep_until_ns(t_ns); }
};

// Hangs for 600 ms in its first frame, as a stuck estimator would.
class StallingSink final : public vio::firmware::SampleSink {
 public:
  void on_imu(const vio::hal::ImuSample&) noexcept override {}
  void on_frame(const vio::hal::Frame&) noexcept override {
    if (stalled_.exchange(true)) return;
    in_stall.store(true);
    vio::rt::sleep_for_ns(600'000'000);
    in_stall.store(false);
  }
  std::atomic<bool> in_stall{false};

 private:
  std::atomic<bool> stalled_{false};
};

std::uint64_t loops_of(const std::vector<vio::firmware::ThreadProgress>& v, const std::string& name) {
  for (const auto& t : v) {
    if (t.name == name) return t.loops;
  }
  ADD_FAILURE() << "no thread " << name;
  return 0;
}

}  // namespace

TEST(PipelineProgress, AStuckStageStopsTheWatchdogPings) {
  MonotonicTestClock clock;
  const std::int64_t t0 = clock.now_ns() + 300'000'000;
  vio::drivers::FakeImu imu(clock, vio::drivers::FakeImu::stationary(t0, 5'000'000, 300));  // 1.5 s at 200 Hz
  vio::drivers::FakeCameraConfig cc;
  for (int k = 0; k < 20; ++k) cc.schedule_t_ns.push_back(t0 + 2'500'000 + k * 50'000'000LL);
  vio::drivers::FakeCamera camera(clock, cc);
  StallingSink sink;
  vio::firmware::SensorPipeline pipeline(imu, camera, sink, vio::firmware::SensorPipelineConfig{});
  EXPECT_TRUE(pipeline.progress().empty());  // not started
  ASSERT_EQ(pipeline.start(), "");
  ASSERT_EQ(pipeline.progress().size(), 3u);  // estimator, imu, camera (no publisher)

  const std::string path = "/tmp/vio_progress_test_" + std::to_string(::getpid());
  const int rx = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
  ::unlink(path.c_str());
  ASSERT_EQ(::bind(rx, reinterpret_cast<const sockaddr*>(&addr), sizeof addr), 0);
  const vio::firmware::SdNotify notify(path);
  vio::firmware::SystemdWatchdog watchdog(notify, 200'000);  // a check every 100 ms

  const std::int64_t deadline = clock.now_ns() + 5'000'000'000;
  while (!sink.in_stall.load() && clock.now_ns() < deadline) vio::rt::sleep_for_ns(1'000'000);
  ASSERT_TRUE(sink.in_stall.load());
  EXPECT_EQ(watchdog.tick(0, pipeline.progress(), ""), vio::firmware::SystemdWatchdog::Tick::not_due);  // baseline
  const auto before = pipeline.progress();
  vio::rt::sleep_for_ns(200'000'000);
  const auto during = pipeline.progress();
  ASSERT_TRUE(sink.in_stall.load()) << "the stall ended too early for the check";
  EXPECT_EQ(loops_of(during, "vio-estimator"), loops_of(before, "vio-estimator"));
  EXPECT_GT(loops_of(during, "vio-imu"), loops_of(before, "vio-imu"));
  EXPECT_GT(loops_of(during, "vio-camera"), loops_of(before, "vio-camera"));
  EXPECT_EQ(watchdog.tick(100'000'000, during, ""), vio::firmware::SystemdWatchdog::Tick::withheld);
  EXPECT_EQ(watchdog.stalled(), "vio-estimator");

  while (sink.in_stall.load()) vio::rt::sleep_for_ns(1'000'000);
  vio::rt::sleep_for_ns(20'000'000);
  EXPECT_EQ(watchdog.tick(200'000'000, pipeline.progress(), ""), vio::firmware::SystemdWatchdog::Tick::pinged);

  while (!pipeline.finished() && clock.now_ns() < deadline) vio::rt::sleep_for_ns(5'000'000);
  ASSERT_TRUE(pipeline.finished());
  for (const auto& t : pipeline.progress()) EXPECT_TRUE(t.exited) << t.name;
  // Finished threads do not count as stalled.
  EXPECT_EQ(watchdog.tick(300'000'000, pipeline.progress(), ""), vio::firmware::SystemdWatchdog::Tick::pinged);
  pipeline.stop();
  ::close(rx);
  ::unlink(path.c_str());
}
