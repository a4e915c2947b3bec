// vio-sim's timestamp faults end to end: dup_ts / ooo_ts / jump_ts write what they say (through
// EurocWriter's fault-injection option), EurocDataset refuses each by default naming the file and
// the exact line, and with EurocBadTimestamp::skip it skips exactly the injected rows, counted by
// kind, leaving strictly increasing stamps on the IMU grid.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "vio/drivers/replay/euroc_dataset.hpp"
#include "vio/drivers/replay/euroc_format_error.hpp"
#include "vio/tools/sim/simulator.hpp"

namespace vio::tools {
namespace {
namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  const fs::path p = fs::path(::testing::TempDir()) /
                     ("vio_sim_ts_" + name + "_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()));
  fs::remove_all(p);
  return p;
}

// 3 s, a 188 x 120 camera at 5 Hz without motion blur: the IMU is what matters here.
SimulationConfig fast_config(const std::string& faults, uint64_t seed) {
  SimulationConfig c = default_simulation_config();
  c.duration_s = 3.0;
  c.seed = seed;
  c.camera_rate_hz = 5.0;
  c.photometric.blur_max_subframes = 1;
  for (core::CameraCalibration& cam : c.cameras) cam = downscaled_camera(cam, 4);
  c.faults = parse_fault_spec(faults);
  return c;
}

struct SimRun {
  std::vector<drivers::EurocImuRow> rows;  // as written, in file order
  SimulationStats stats;
  int64_t t_begin_ns = 0;
  int64_t period_ns = 0;
  fs::path dir;
};

// The same config twice: into memory (to know what was written) and onto disk (to read it back).
SimRun simulate(const std::string& name, const SimulationConfig& config) {
  SimRun run;
  {
    Simulator sim(config);
    MemoryDatasetSink memory;
    run.stats = sim.run(memory);
    run.rows = memory.imu_rows;
    run.t_begin_ns = sim.t_begin_ns();
    run.period_ns = sim.imu_period_ns();
  }
  run.dir = fresh_dir(name);
  Simulator sim(config);
  EurocDatasetSink sink(run.dir, config);
  const SimulationStats disk = sim.run(sink);
  EXPECT_EQ(disk.imu_rows, run.stats.imu_rows) << "same seed, same rows";
  return run;
}

std::string open_error(const fs::path& dir) {
  try {
    (void)drivers::EurocDataset::open(dir);
  } catch (const drivers::EurocFormatError& e) {
    return e.what();
  }
  return "<no error>";
}

drivers::EurocDataset open_skipping(const fs::path& dir) {
  drivers::EurocDatasetOptions opt;
  opt.csv.on_bad_timestamp = drivers::EurocBadTimestamp::skip;
  return drivers::EurocDataset::open(dir, opt);
}

std::string line(std::size_t row) { return std::to_string(row + 2); }  // header is line 1
std::string where(const SimRun& run, std::size_t row) {
  return (run.dir / "mav0" / "imu0" / "data.csv").string() + ":" + line(row) + ": ";
}

// Skip mode keeps exactly the rows that carry their true stamp: strictly increasing, on the grid.
void expect_clean_after_skip(const SimRun& run, const drivers::EurocDataset& ds) {
  const auto& st = run.stats;
  const std::size_t injected = st.imu_dup_ts + st.imu_ooo_ts + st.imu_jump_ts;
  EXPECT_EQ(ds.imu_csv_report().skipped_duplicate, st.imu_dup_ts);
  EXPECT_EQ(ds.imu_csv_report().skipped_non_monotonic, st.imu_ooo_ts);
  EXPECT_EQ(ds.imu_csv_report().skipped_forward_jump, st.imu_jump_ts);
  ASSERT_EQ(ds.imu().size(), st.imu_rows - injected);
  for (std::size_t k = 0; k < ds.imu().size(); ++k) {
    const int64_t t = ds.imu()[k].t_ns;
    EXPECT_EQ((t - run.t_begin_ns) % run.period_ns, 0) << "row " << k << " is off the IMU grid: " << t;
    if (k > 0) {
      ASSERT_GT(t, ds.imu()[k - 1].t_ns) << k;
    }
  }
  ASSERT_TRUE(ds.groundtruth().has_value());
  EXPECT_EQ(ds.groundtruth()->size(), st.groundtruth_rows) << "ground truth is never faulty";
}

// By default the reader's error contains `expected`; in skip mode the dataset is clean.
void expect_refused_then_skipped(const SimRun& run, const std::string& expected) {
  const std::string msg = open_error(run.dir);
  EXPECT_NE(msg.find(expected), std::string::npos) << msg << "\nexpected: " << expected;
  expect_clean_after_skip(run, open_skipping(run.dir));
  fs::remove_all(run.dir);
}

TEST(SimTimestampFaults, DuplicatesAreTrueDuplicatesRejectedAtTheirLine) {
  const SimRun run = simulate("dup", fast_config("dup_ts=0.02", 11));
  ASSERT_GE(run.stats.imu_dup_ts, 3U);
  std::size_t first = 0, dups = 0;
  for (std::size_t k = 1; k < run.rows.size(); ++k) {
    if (run.rows[k].t_ns == run.rows[k - 1].t_ns) {
      if (dups++ == 0) first = k;
    }
  }
  EXPECT_EQ(dups, run.stats.imu_dup_ts) << "every dup_ts row repeats its predecessor's stamp exactly";
  const std::string expected = where(run, first) + "duplicate timestamp " + std::to_string(run.rows[first].t_ns) +
                               " (also on line " + line(first - 1) + "); expected strictly increasing timestamps";
  expect_refused_then_skipped(run, expected);
}

TEST(SimTimestampFaults, OutOfOrderRowsAreRejectedAtTheirLine) {
  const SimRun run = simulate("ooo", fast_config("ooo_ts=0.02", 12));
  ASSERT_GE(run.stats.imu_ooo_ts, 3U);
  std::size_t first = 0, back = 0;
  for (std::size_t k = 1; k < run.rows.size(); ++k) {
    if (run.rows[k].t_ns < run.rows[k - 1].t_ns) {
      EXPECT_EQ(run.rows[k - 1].t_ns - run.rows[k].t_ns, run.period_ns) << "a swap of neighbours";
      if (back++ == 0) first = k;
    }
  }
  EXPECT_EQ(back, run.stats.imu_ooo_ts);
  const std::string expected = where(run, first) + "timestamp " + std::to_string(run.rows[first].t_ns) +
                               " is earlier than " + std::to_string(run.rows[first - 1].t_ns) + " on line " +
                               line(first - 1) + "; expected strictly increasing timestamps";
  expect_refused_then_skipped(run, expected);
}

TEST(SimTimestampFaults, ForwardJumpsAreRejectedAtTheOutlierLine) {
  const SimRun run = simulate("jump", fast_config("jump_ts=0.01", 13));
  ASSERT_GE(run.stats.imu_jump_ts, 2U);
  std::size_t first = 0, jumps = 0;
  for (std::size_t k = 1; k + 1 < run.rows.size(); ++k) {
    if (run.rows[k].t_ns - run.rows[k - 1].t_ns == run.period_ns + kTimestampJumpNs) {
      EXPECT_EQ(run.rows[k + 1].t_ns - run.rows[k - 1].t_ns, 2 * run.period_ns) << "the next row is back on time";
      if (jumps++ == 0) first = k;
    }
  }
  EXPECT_EQ(jumps, run.stats.imu_jump_ts);
  const std::string expected = where(run, first) + "timestamp " + std::to_string(run.rows[first].t_ns) +
                               " jumps ahead of the rows after it (" + std::to_string(run.rows[first + 1].t_ns) +
                               " on line " + line(first + 1) + ", " + std::to_string(run.rows[first + 2].t_ns) +
                               " on line " + line(first + 2) + ")";
  expect_refused_then_skipped(run, expected);
}

TEST(SimTimestampFaults, AllThreeTogetherAreCountedApart) {
  const SimRun run = simulate("all", fast_config("dup_ts=0.02,ooo_ts=0.02,jump_ts=0.01,drop=0.2,jitter_ms=1", 14));
  EXPECT_GE(run.stats.imu_dup_ts, 2U);
  EXPECT_GE(run.stats.imu_ooo_ts, 2U);
  EXPECT_GE(run.stats.imu_jump_ts, 1U);
  EXPECT_NE(open_error(run.dir).find("imu0/data.csv:"), std::string::npos);
  const drivers::EurocDataset ds = open_skipping(run.dir);
  expect_clean_after_skip(run, ds);
  EXPECT_EQ(ds.cam0().csv_report().skipped(), 0U) << "camera stamps are not touched by IMU faults";
  fs::remove_all(run.dir);
}

TEST(SimTimestampFaults, NewKeysAreParsedAndChecked) {
  const FaultSpec f = parse_fault_spec("ooo_ts=0.5,jump_ts=0.001");
  EXPECT_DOUBLE_EQ(f.ooo_ts, 0.5);
  EXPECT_DOUBLE_EQ(f.jump_ts, 0.001);
  EXPECT_TRUE(f.has_timestamp_faults());
  EXPECT_FALSE(f.empty());
  EXPECT_FALSE(parse_fault_spec("drop=0.1").has_timestamp_faults());
  try {
    parse_fault_spec("jump_ts=2");
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'jump_ts=2'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("fraction in [0, 1]"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace vio::tools
