// GpiodEdges and GpiodOutput against the kernel's GPIO simulator (gpio-sim, configfs) in a qemu
// guest (tests/hil/run-guest.sh with gpio-sim.ko from build-gpio-sim.sh). The simulated line is
// driven from "outside" through the simulator's sysfs pull attribute, which raises real interrupts
// through irq_sim; the v1 uAPI line events that libgpiod 1.6 reads carry the kernel's stamps.
// Interop with the libgpiod 1.6 tools (gpioinfo, gpioset, gpioget, gpiomon) is checked too.
// Under TCG emulation the printed latencies only show that the calls work, not real-time figures.
#include <gtest/gtest.h>
#include <sys/mount.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "vio/drivers/gpiod/gpiod_edges.hpp"
#include "vio/drivers/gpiod/gpiod_output.hpp"
#include "vio/rt/clock.hpp"

namespace vio::drivers {
namespace {

namespace fs = std::filesystem;
constexpr std::int64_t ms = 1'000'000;
const fs::path kConfigfs = "/sys/kernel/config";
const fs::path kSimRoot = "/sys/kernel/config/gpio-sim";

int sh(const std::string& cmd) {
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}
std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  std::string t = s.str();
  while (!t.empty() && (t.back() == '\n' || t.back() == ' ')) t.pop_back();
  return t;
}
bool put(const fs::path& p, const std::string& v) {
  std::ofstream out(p);
  out << v << '\n';
  out.flush();
  return static_cast<bool>(out);
}

// One simulated chip of 8 lines, live for the test's lifetime.
class SimChip {
 public:
  explicit SimChip(const std::string& name) : dir_(kSimRoot / name) {
    fs::create_directory(dir_);
    fs::create_directory(dir_ / "bank0");
    put(dir_ / "bank0" / "num_lines", "8");
    fs::create_directory(dir_ / "bank0" / "line0");
    put(dir_ / "bank0" / "line0" / "name", "imu-drdy");
    ok_ = put(dir_ / "live", "1");
    chip_ = slurp(dir_ / "bank0" / "chip_name");
    for (const auto& dev : fs::directory_iterator("/sys/devices/platform")) {
      if (dev.path().filename().string().rfind("gpio-sim.", 0) == 0 && fs::exists(dev.path() / chip_)) {
        sysfs_ = dev.path() / chip_;
      }
    }
    ok_ = ok_ && !chip_.empty() && !sysfs_.empty();
  }
  ~SimChip() {
    put(dir_ / "live", "0");
    std::error_code ec;
    fs::remove(dir_ / "bank0" / "line0", ec);
    fs::remove(dir_ / "bank0", ec);
    fs::remove(dir_, ec);
  }
  bool ok() const { return ok_; }
  const std::string& chip() const { return chip_; }
  // Drives line `offset` from outside (the simulator's pull); returns CLOCK_MONOTONIC before.
  std::int64_t pull(unsigned offset, bool up) const {
    const std::int64_t t = rt::monotonic_now_ns();
    EXPECT_TRUE(put(sysfs_ / ("sim_gpio" + std::to_string(offset)) / "pull", up ? "pull-up" : "pull-down"));
    return t;
  }
  int value(unsigned offset) const { return std::stoi(slurp(sysfs_ / ("sim_gpio" + std::to_string(offset)) / "value")); }
  bool go_offline() const { return put(dir_ / "live", "0"); }

 private:
  fs::path dir_;
  fs::path sysfs_;
  std::string chip_;
  bool ok_ = false;
};

class GpiodHil : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (geteuid() == 0 && !fs::exists(kSimRoot)) {
      (void)::mount("none", kConfigfs.c_str(), "configfs", 0, nullptr);
    }
  }
  void SetUp() override {
    if (geteuid() != 0 || !fs::exists(kSimRoot)) {
      GTEST_SKIP() << "needs root and gpio-sim (configfs " << kSimRoot << "): run through tests/hil/run-guest.sh";
    }
  }
};

GpiodEdgesConfig edges_config(const SimChip& sim, std::vector<std::uint32_t> lines,
                              GpioEdgeKind kind = GpioEdgeKind::both) {
  GpiodEdgesConfig c;
  c.chip = sim.chip();
  c.lines = std::move(lines);
  c.edges = kind;
  c.consumer = "vio-hil";
  return c;
}

TEST_F(GpiodHil, EdgesCarryMonotonicKernelTimestamps) {
  SimChip sim("edges");
  ASSERT_TRUE(sim.ok());
  GpiodEdges edges(edges_config(sim, {0}));
  EXPECT_EQ(edges.chip_name(), sim.chip());
  EXPECT_NE(edges.chip_label().find("gpio-sim"), std::string::npos) << edges.chip_label();
  hal::GpioEdge e;
  EXPECT_EQ(edges.wait(e, 0), hal::IoStatus::timeout);
  const int n = 20;
  std::int64_t last = 0;
  std::int64_t worst_after_ns = 0;
  for (int k = 0; k < n; ++k) {
    const bool up = k % 2 == 0;
    const std::int64_t before = sim.pull(0, up);
    ASSERT_EQ(edges.wait(e, 1000 * ms), hal::IoStatus::ok) << "edge " << k;
    const std::int64_t after = rt::monotonic_now_ns();
    EXPECT_EQ(e.rising, up);
    EXPECT_EQ(e.line, 0U);
    EXPECT_EQ(e.seq, static_cast<std::uint64_t>(k));
    EXPECT_GE(e.t_ns, before) << "kernel stamp on CLOCK_MONOTONIC, after the pull was written";
    EXPECT_LE(e.t_ns, after);
    EXPECT_GT(e.t_ns, last);
    worst_after_ns = std::max(worst_after_ns, e.t_ns - before);
    last = e.t_ns;
  }
  std::printf("%d edges, stamps at most %.1f us after the sysfs write began\n", n, rt::us_from_ns(worst_after_ns));
  const GpiodEdgesStats s = edges.detailed_stats();
  EXPECT_EQ(s.hal.edges, static_cast<std::uint64_t>(n));
  EXPECT_EQ(s.hal.dropped, 0U);
  EXPECT_EQ(s.fifo_full_reads, 0U);
}

TEST_F(GpiodHil, TwoLinesMergedInTimeOrderAndRisingOnly) {
  SimChip sim("merge");
  ASSERT_TRUE(sim.ok());
  {
    GpiodEdges edges(edges_config(sim, {1, 2}));
    // Both lines change before anything is read: the merge must order by kernel stamp. 20 ms
    // apart, so each interrupt thread has run (and read the level) before the next change, and
    // all four events are queued before the first wait() (see gpiod_edges.hpp on both).
    for (const auto& [line, up] : {std::pair{2U, true}, {1U, true}, {2U, false}, {1U, false}}) {
      sim.pull(line, up);
      (void)rt::sleep_for_ns(20 * ms);
    }
    (void)rt::sleep_for_ns(100 * ms);
    const std::uint32_t want_line[] = {2, 1, 2, 1};
    const bool want_rising[] = {true, true, false, false};
    std::int64_t last = 0;
    for (int k = 0; k < 4; ++k) {
      hal::GpioEdge e;
      ASSERT_EQ(edges.wait(e, 1000 * ms), hal::IoStatus::ok);
      EXPECT_EQ(e.line, want_line[k]) << k;
      EXPECT_EQ(e.rising, want_rising[k]) << k;
      EXPECT_GT(e.t_ns, last);
      last = e.t_ns;
    }
  }
  GpiodEdges rising(edges_config(sim, {3}, GpioEdgeKind::rising));
  for (int k = 0; k < 6; ++k) {
    sim.pull(3, k % 2 == 0);
    // irq_sim drops an edge that comes while the line's interrupt is masked for its (one-shot)
    // thread, which takes milliseconds under TCG; real edge-triggered controllers latch it.
    (void)rt::sleep_for_ns(10 * ms);
  }
  int got = 0;
  hal::GpioEdge e;
  while (rising.wait(e, 100 * ms) == hal::IoStatus::ok) {
    EXPECT_TRUE(e.rising);
    ++got;
  }
  EXPECT_EQ(got, 3);
}

TEST_F(GpiodHil, KernelFifoOverflowIsDetected) {
  SimChip sim("overflow");
  ASSERT_TRUE(sim.ok());
  GpiodEdges edges(edges_config(sim, {0}));
  // 39 edges unread: the v1 FIFO keeps the first 16, the kernel drops 23 (odd, so the next edge
  // repeats the direction of the 16th and betrays the loss). 10 ms apart: the v1 interrupt thread
  // labels an edge by the level it reads when it runs, so edges closer than its latency (ms
  // under TCG) could be labelled wrongly.
  for (int k = 0; k < 39; ++k) {
    sim.pull(0, k % 2 == 0);
    (void)rt::sleep_for_ns(10 * ms);
  }
  hal::GpioEdge e;
  std::vector<hal::GpioEdge> got;
  while (edges.wait(e, 200 * ms) == hal::IoStatus::ok) got.push_back(e);
  ASSERT_EQ(got.size(), 16U);
  EXPECT_FALSE(got.back().rising);
  sim.pull(0, false);  // the 40th edge, falling again (the line is high after the 39th)
  ASSERT_EQ(edges.wait(e, 1000 * ms), hal::IoStatus::ok);
  EXPECT_FALSE(e.rising);
  EXPECT_EQ(e.seq, got.back().seq + 2) << "a gap in seq for the lost edges (a lower bound of 1)";
  const GpiodEdgesStats s = edges.detailed_stats();
  std::printf("overflow: %llu edges, %llu dropped (lower bound), %llu full-FIFO reads\n",
              static_cast<unsigned long long>(s.hal.edges), static_cast<unsigned long long>(s.hal.dropped),
              static_cast<unsigned long long>(s.fifo_full_reads));
  EXPECT_EQ(s.fifo_full_reads, 1U);
  EXPECT_EQ(s.direction_repeats, 1U);
  EXPECT_EQ(s.hal.dropped, 1U);
}

TEST_F(GpiodHil, OutputDrivesTheLineAndRecordsTheTriggerTime) {
  SimChip sim("output");
  ASSERT_TRUE(sim.ok());
  {
    GpiodOutputConfig c;
    c.chip = "/dev/" + sim.chip();  // by path this time
    c.line = 4;
    c.consumer = "vio-trigger";
    GpiodOutput out(c);
    EXPECT_EQ(sim.value(4), 0);
    EXPECT_EQ(sh("/usr/bin/gpioinfo " + sim.chip() + " | grep 'line   4:.*\"vio-trigger\".*output'"), 0)
        << "gpioinfo shows our request";
    for (int k = 0; k < 10; ++k) {
      const bool level = k % 2 == 0;
      const std::int64_t before = rt::monotonic_now_ns();
      std::int64_t t = 0;
      ASSERT_EQ(out.set(level, &t), hal::IoStatus::ok);
      EXPECT_GE(t, before);
      EXPECT_LE(t, rt::monotonic_now_ns());
      EXPECT_EQ(sim.value(4), level ? 1 : 0) << "the simulator sees the level we drove";
    }
    const GpiodOutputStats s = out.stats();
    EXPECT_EQ(s.writes, 10U);
    EXPECT_GT(s.max_write_duration_ns, 0);
    std::printf("trigger writes: last %.1f us, max %.1f us\n", rt::us_from_ns(s.last_write_duration_ns),
                rt::us_from_ns(s.max_write_duration_ns));
    EXPECT_NE(sh("/usr/bin/gpioget " + sim.chip() + " 4 > /dev/null 2>&1"), 0) << "held by us";
  }
  sim.pull(4, true);
  EXPECT_EQ(sh("test \"$(/usr/bin/gpioget " + sim.chip() + " 4)\" = 1"), 0) << "released: gpioget reads it";
}

TEST_F(GpiodHil, LibgpiodToolsInterop) {
  SimChip sim("tools");
  ASSERT_TRUE(sim.ok());
  // A line held by gpioset: our request fails naming the holder.
  ASSERT_EQ(sh("/usr/bin/gpioset --mode=signal " + sim.chip() + " 5=1 & echo $! > /tmp/gpioset.pid"), 0);
  (void)rt::sleep_for_ns(300 * ms);
  EXPECT_EQ(sim.value(5), 1) << "gpioset drives the simulated line";
  try {
    GpiodEdges busy(edges_config(sim, {5}));
    ADD_FAILURE() << "requested a line gpioset holds";
  } catch (const std::runtime_error& ex) {
    const std::string m = ex.what();
    EXPECT_NE(m.find("line 5"), std::string::npos) << m;
    EXPECT_NE(m.find("'gpioset'"), std::string::npos) << m;
    EXPECT_NE(m.find("EBUSY"), std::string::npos) << m;
  }
  (void)sh("kill $(cat /tmp/gpioset.pid); sleep 0.2");

  // gpiomon stamps (the raw kernel event time) lie on the same clock as ours: CLOCK_MONOTONIC.
  ASSERT_EQ(sh("/usr/bin/gpiomon --num-events=2 --format='%e %s.%n' " + sim.chip() +
               " 6 > /tmp/gpiomon.txt 2>&1 & echo $! > /tmp/gpiomon.pid"),
            0);
  (void)rt::sleep_for_ns(500 * ms);
  const std::int64_t t_up = sim.pull(6, true);
  (void)rt::sleep_for_ns(50 * ms);
  const std::int64_t t_down = sim.pull(6, false);
  const std::int64_t t_end = rt::monotonic_now_ns();
  (void)sh("for i in 1 2 3 4 5 6 7 8 9 10; do kill -0 $(cat /tmp/gpiomon.pid) 2>/dev/null || break; sleep 0.2; done");
  std::ifstream in("/tmp/gpiomon.txt");
  int type_up = -1, type_down = -1;
  long long s_up = 0, ns_up = 0, s_down = 0, ns_down = 0;
  char dot = 0;
  ASSERT_TRUE(in >> type_up >> s_up >> dot >> ns_up >> type_down >> s_down >> dot >> ns_down)
      << "gpiomon output: " << slurp("/tmp/gpiomon.txt");
  EXPECT_EQ(type_up, 1) << "rising";
  EXPECT_EQ(type_down, 0) << "falling";
  const std::int64_t mon_up = s_up * 1'000'000'000LL + ns_up;
  const std::int64_t mon_down = s_down * 1'000'000'000LL + ns_down;
  EXPECT_GE(mon_up, t_up);
  EXPECT_LT(mon_up, t_down);
  EXPECT_GE(mon_down, t_down);
  EXPECT_LE(mon_down, t_end);

  // And a line we hold is seen as used by gpioinfo, with our consumer name.
  GpiodEdges ours(edges_config(sim, {7}));
  EXPECT_EQ(sh("/usr/bin/gpioinfo " + sim.chip() + " | grep 'line   7:.*\"vio-hil\".*input'"), 0);
}

TEST_F(GpiodHil, ChipRemovalIsNoDevice) {
  SimChip sim("removal");
  ASSERT_TRUE(sim.ok());
  GpiodEdges edges(edges_config(sim, {0}));
  ASSERT_TRUE(sim.go_offline());
  hal::GpioEdge e;
  const std::int64_t t0 = rt::monotonic_now_ns();
  const hal::IoStatus s = edges.wait(e, 500 * ms);
  std::printf("wait after the chip went away: %s after %.1f ms\n", hal::to_string(s),
              rt::ms_from_ns(rt::monotonic_now_ns() - t0));
  EXPECT_EQ(s, hal::IoStatus::no_device);
  EXPECT_EQ(edges.wait(e, 0), hal::IoStatus::no_device) << "lasting";
  EXPECT_EQ(edges.stats().read_errors, 1U);
}

}  // namespace
}  // namespace vio::drivers
