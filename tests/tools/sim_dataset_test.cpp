// End-to-end: vio-sim's Simulator writing through EurocWriter, read back with EurocDataset; same seed
// gives the same bytes; faults do what the spec says; bad specs and configs give clear errors.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "vio/drivers/replay/euroc_dataset.hpp"
#include "vio/tools/sim/simulator.hpp"

namespace vio::tools {
namespace {
namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  const fs::path p = fs::path(::testing::TempDir()) / ("vio_sim_" + name + "_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()));
  fs::remove_all(p);
  return p;
}

SimulationConfig small_config(double duration_s, uint64_t seed) {
  SimulationConfig c = default_simulation_config();
  c.duration_s = duration_s;
  c.seed = seed;
  // A quarter-resolution EuRoC cam0 (188 x 120) keeps fault tests fast; geometry tests use full size.
  for (core::CameraCalibration& cam : c.cameras) cam = downscaled_camera(cam, 4);
  return c;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary | std::ios::ate);
  const auto size = static_cast<std::size_t>(in.tellg());
  std::string s(size, '\0');
  in.seekg(0);
  in.read(s.data(), static_cast<std::streamsize>(size));
  return s;
}

TEST(SimDataset, WrittenDatasetReadsBackThroughEurocReader) {
  SimulationConfig config = default_simulation_config();  // full 752 x 480 EuRoC cameras
  config.duration_s = 1.5;
  config.stereo = true;
  const fs::path dir = fresh_dir("readback");
  Simulator sim(config);
  SimulationStats st;
  {
    EurocDatasetSink sink(dir, config);
    st = sim.run(sink);
  }
  const drivers::EurocDataset ds = drivers::EurocDataset::open(dir);
  const std::size_t instants = static_cast<std::size_t>((sim.t_end_ns() - sim.t_begin_ns()) / sim.camera_period_ns()) + 1;
  const std::size_t imu = static_cast<std::size_t>((sim.t_end_ns() - sim.t_begin_ns()) / sim.imu_period_ns()) + 1;
  EXPECT_EQ(instants, 31u);
  ASSERT_EQ(ds.camera_count(), 2u);
  EXPECT_EQ(ds.cam0().frames().size(), instants);
  EXPECT_EQ(ds.cam1()->frames().size(), instants);
  EXPECT_EQ(ds.imu().size(), imu);
  ASSERT_TRUE(ds.groundtruth().has_value());
  EXPECT_EQ(ds.groundtruth()->size(), imu);
  EXPECT_EQ(ds.imu_info().rate_hz, 200.0);
  EXPECT_EQ(ds.cam0().info().width_px, 752);
  EXPECT_EQ(st.frames_written, 2 * instants);
  const cv::Mat img = ds.cam0().load_image(10);
  EXPECT_EQ(img.cols, 752);
  EXPECT_EQ(img.rows, 480);
  cv::Scalar mean, sd;
  cv::meanStdDev(img, mean, sd);
  EXPECT_GT(mean[0], 30.0);
  EXPECT_GT(sd[0], 10.0) << "a textured scene, not a flat image";
  // Ground truth and IMU share stamps; the GT quaternion is unit.
  const auto& gt = ds.groundtruth()->at(100);
  EXPECT_EQ(gt.t_ns, ds.imu()[100].t_ns);
  EXPECT_NEAR(Eigen::Vector4d(gt.q_w_i_xyzw[0], gt.q_w_i_xyzw[1], gt.q_w_i_xyzw[2], gt.q_w_i_xyzw[3]).norm(), 1.0, 1e-12);
  fs::remove_all(dir);
}

TEST(SimDataset, SameSeedGivesIdenticalBytes) {
  SimulationConfig config = small_config(2.0, 77);
  config.stereo = true;
  config.faults = parse_fault_spec("drop=0.2,jitter_ms=1,dup_ts=0.05");
  const fs::path a = fresh_dir("det_a"), b = fresh_dir("det_b");
  for (const fs::path& d : {a, b}) {
    Simulator sim(config);
    EurocDatasetSink sink(d, config);
    sim.run(sink);
  }
  std::size_t compared = 0;
  for (const auto& e : fs::recursive_directory_iterator(a)) {
    if (!e.is_regular_file()) continue;
    const fs::path rel = fs::relative(e.path(), a);
    ASSERT_TRUE(fs::exists(b / rel)) << rel;
    EXPECT_EQ(slurp(e.path()), slurp(b / rel)) << rel;
    ++compared;
  }
  EXPECT_GT(compared, 40u);
  // A different seed changes the data.
  SimulationConfig other = config;
  other.seed = 78;
  const fs::path c = fresh_dir("det_c");
  {
    Simulator sim(other);
    EurocDatasetSink sink(c, other);
    sim.run(sink);
  }
  EXPECT_NE(slurp(a / "mav0/imu0/data.csv"), slurp(c / "mav0/imu0/data.csv"));
  for (const fs::path& d : {a, b, c}) fs::remove_all(d);
}

TEST(SimFaults, DropHalfKeepsAboutHalfTheFrames) {
  SimulationConfig config = small_config(10.0, 3);
  config.faults = parse_fault_spec("drop=0.5");
  Simulator sim(config);
  MemoryDatasetSink sink;
  const SimulationStats st = sim.run(sink);
  const double instants = static_cast<double>(st.frames_written + st.frames_dropped);
  EXPECT_EQ(instants, 201.0);
  const double kept = static_cast<double>(sink.frames.size()) / instants;
  EXPECT_GT(kept, 0.40);  // binomial(201, 0.5): 3.0 sigma = 0.106
  EXPECT_LT(kept, 0.60);
  EXPECT_EQ(sink.imu_rows.size(), sink.gt_rows.size()) << "IMU untouched by frame drops";
}

double mean_of(const cv::Mat& m) { return cv::mean(m)[0]; }

TEST(SimFaults, BlackDarkSaturateFreezeAndImuFaults) {
  SimulationConfig config = small_config(6.0, 4);
  config.faults = parse_fault_spec(
      "black=1-1.5,dark=2-2.5,saturate=3-3.2,freeze=4-4.5,imu_gap=1-1.1,imu_saturate=5-5.05,imu_stuck=2-3");
  Simulator sim(config);
  MemoryDatasetSink sink;
  sim.run(sink);
  auto rel = [&](int64_t t) { return static_cast<double>(t - sim.t_begin_ns()) * 1e-9; };
  std::size_t black = 0, dark = 0, saturated = 0, frozen = 0;
  double normal_mean = 0.0;
  std::size_t normal = 0;
  const cv::Mat* before_freeze = nullptr;
  for (const auto& f : sink.frames) {
    const double t = rel(f.t_ns);
    if (t < 4.0) before_freeze = &f.image;
    if (t >= 1.0 && t <= 1.5) {
      EXPECT_EQ(cv::countNonZero(f.image), 0) << "black frame at " << t;
      ++black;
    } else if (t >= 2.0 && t <= 2.5) {
      EXPECT_LT(mean_of(f.image), 15.0) << "dark frame at " << t;
      ++dark;
    } else if (t >= 3.0 && t <= 3.2) {
      EXPECT_GT(cv::countNonZero(f.image == 255), f.image.total() * 8 / 10) << "saturated frame at " << t;
      ++saturated;
    } else if (t >= 4.0 && t <= 4.5) {
      ASSERT_NE(before_freeze, nullptr);
      EXPECT_EQ(cv::countNonZero(f.image != *before_freeze), 0) << "frozen frame at " << t;
      ++frozen;
    } else {
      normal_mean += mean_of(f.image);
      ++normal;
    }
  }
  // 20 Hz frames in the ranges (an end point may fall either side of the bound in floating point).
  EXPECT_GE(black, 10u);
  EXPECT_GE(dark, 10u);
  EXPECT_GE(saturated, 4u);
  EXPECT_GE(frozen, 10u);
  EXPECT_GT(normal_mean / static_cast<double>(normal), 40.0);
  // Consecutive normal frames differ (the camera moves and noise is fresh), so the freeze check means something.
  EXPECT_NE(cv::countNonZero(sink.frames[60].image != sink.frames[61].image), 0);

  std::size_t gap_rows = 0, sat_rows = 0, stuck_rows = 0;
  double stuck_z = 0.0, live_before = 0.0, prev_x = 0.0;
  bool gyro_x_moves = false;
  for (const auto& r : sink.imu_rows) {
    const double t = rel(r.t_ns);
    if (t < 2.0) live_before = r.gyro_rps[2];
    if (t >= 2.0 && t <= 3.0) {
      if (stuck_rows == 0) stuck_z = r.gyro_rps[2];
      EXPECT_EQ(r.gyro_rps[2], stuck_z) << "stuck axis changed at " << t;
      if (stuck_rows > 0 && r.gyro_rps[0] != prev_x) gyro_x_moves = true;
      prev_x = r.gyro_rps[0];
      ++stuck_rows;
    }
    if (t >= 1.0 && t <= 1.1) ++gap_rows;
    if (t >= 5.0 && t <= 5.05) {
      ++sat_rows;
      EXPECT_EQ(std::abs(r.gyro_rps[0]), kGyroFullScaleRps);
      EXPECT_EQ(std::abs(r.accel_mps2[2]), kAccelFullScaleMps2);
    }
  }
  std::size_t gt_in_gap = 0;
  for (const auto& g : sink.gt_rows) {
    const double t = rel(g.t_ns);
    if (t >= 1.0 && t <= 1.1) ++gt_in_gap;
  }
  EXPECT_EQ(gap_rows, 0u);
  EXPECT_GE(gt_in_gap, 20u);
  EXPECT_GE(sat_rows, 10u);
  EXPECT_GE(stuck_rows, 200u);
  EXPECT_EQ(stuck_z, live_before) << "the stuck axis holds the reading from just before the range";
  EXPECT_TRUE(gyro_x_moves) << "only the z axis is stuck";
  EXPECT_EQ(sink.gt_rows.size(), sink.imu_rows.size() + gt_in_gap) << "ground truth stays complete through the gap";
}

TEST(SimFaults, JitterAndDuplicateStamps) {
  SimulationConfig config = small_config(3.0, 5);
  config.faults = parse_fault_spec("jitter_ms=2,dup_ts=0.1");
  Simulator sim(config);
  MemoryDatasetSink sink;
  const SimulationStats st = sim.run(sink);
  double max_jitter = 0.0;
  for (std::size_t k = 0; k < sink.frames.size(); ++k) {
    const int64_t nominal = sim.t_begin_ns() + static_cast<int64_t>(k) * sim.camera_period_ns();
    max_jitter = std::max(max_jitter, std::abs(static_cast<double>(sink.frames[k].t_ns - nominal)) * 1e-6);
  }
  EXPECT_LE(max_jitter, 2.0);
  EXPECT_GT(max_jitter, 1.0);
  std::size_t dups = 0;
  for (std::size_t k = 1; k < sink.imu_rows.size(); ++k) {
    if (sink.imu_rows[k].t_ns == sink.imu_rows[k - 1].t_ns) ++dups;  // true duplicates
  }
  EXPECT_EQ(dups, st.imu_dup_ts);
  const double frac = static_cast<double>(dups) / static_cast<double>(sink.imu_rows.size());
  EXPECT_GT(frac, 0.05);
  EXPECT_LT(frac, 0.15);
}

TEST(SimFaults, CameraGapAndTimeOffset) {
  // cam_gap leaves the instants out entirely; cam_time_offset_ms shifts every camera stamp, not the IMU.
  SimulationConfig clean_config = small_config(3.0, 7);
  SimulationConfig config = clean_config;
  config.faults = parse_fault_spec("cam_gap=1-2,cam_time_offset_ms=20");
  Simulator clean_sim(clean_config), sim(config);
  MemoryDatasetSink clean, sink;
  (void)clean_sim.run(clean);
  const SimulationStats st = sim.run(sink);
  ASSERT_GT(st.frames_gap, 0u);
  EXPECT_EQ(sink.frames.size() + st.frames_gap, clean.frames.size());
  std::size_t in_gap = 0;
  for (const auto& f : sink.frames) {
    const double t = static_cast<double>(f.t_ns - 20'000'000 - sim.t_begin_ns()) * 1e-9;
    if (t >= 1.0 && t <= 2.0) ++in_gap;
    const int64_t k = (f.t_ns - 20'000'000 - sim.t_begin_ns()) / sim.camera_period_ns();
    EXPECT_EQ(f.t_ns, sim.t_begin_ns() + k * sim.camera_period_ns() + 20'000'000) << "stamp = true time + 20 ms";
  }
  EXPECT_EQ(in_gap, 0u);
  ASSERT_EQ(sink.imu_rows.size(), clean.imu_rows.size());
  for (std::size_t k = 0; k < sink.imu_rows.size(); ++k) EXPECT_EQ(sink.imu_rows[k].t_ns, clean.imu_rows[k].t_ns);
  // The image at a shifted stamp is the image of the true time: same pixels as the clean run's.
  const cv::Mat& a = sink.frames.front().image;
  const cv::Mat& b = clean.frames.front().image;
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
}

TEST(SimFaults, SpecErrorsNameTheKeyAndTheExpectedForm) {
  auto message = [](const char* spec) {
    try {
      parse_fault_spec(spec);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("drop=0.1,bogus=3").find("unknown key 'bogus'"), std::string::npos) << message("drop=0.1,bogus=3");
  EXPECT_NE(message("drop=1.5").find("'drop=1.5'"), std::string::npos);
  EXPECT_NE(message("drop=1.5").find("fraction in [0, 1]"), std::string::npos);
  EXPECT_NE(message("dark=30").find("A-B"), std::string::npos);
  EXPECT_NE(message("black=5-2").find("empty or negative range"), std::string::npos);
  EXPECT_NE(message("freeze=a-b").find("bad number"), std::string::npos);
  EXPECT_NE(message("jitter_ms=-1").find("non-negative"), std::string::npos);
  EXPECT_NE(message("cam_time_offset_ms=2000").find("[-1000, 1000]"), std::string::npos);
  EXPECT_NE(message("cam_gap=3").find("A-B"), std::string::npos);
  EXPECT_DOUBLE_EQ(parse_fault_spec("cam_time_offset_ms=-5").cam_time_offset_ms, -5.0);
  EXPECT_FALSE(parse_fault_spec("cam_time_offset_ms=-5").empty());
  EXPECT_NE(message("drop").find("no '='"), std::string::npos);
  EXPECT_NE(message("drop=0.1,,dark=1-2").find("empty item"), std::string::npos);
  const FaultSpec ok = parse_fault_spec("drop=0.10,dark=30-35,black=12-12.5,saturate=40-41,freeze=50-52,imu_gap=20-20.1,"
                                        "jitter_ms=2,dup_ts=0.01,imu_saturate=60-60.2,dark=70-71");
  EXPECT_DOUBLE_EQ(ok.drop, 0.10);
  ASSERT_EQ(ok.dark.size(), 2u);
  EXPECT_DOUBLE_EQ(ok.dark[1].end_s, 71.0);
  EXPECT_DOUBLE_EQ(ok.imu_gap[0].end_s, 20.1);
  EXPECT_TRUE(parse_fault_spec("").empty());
}

TEST(SimConfig, ConfigFileErrorsNameTheKey) {
  SimulationConfig c = default_simulation_config();
  apply_config_text("imu: {rate_hz: 400}\ncamera: {exposure_ms: 2, noise: false}\n", "sim.yaml", c);
  EXPECT_EQ(c.imu.rate_hz, 400.0);
  EXPECT_DOUBLE_EQ(c.photometric.exposure_s, 0.002);
  EXPECT_FALSE(c.photometric.noise);
  try {
    apply_config_text("camera: {exposure_sec: 2}\n", "sim.yaml", c);
    FAIL() << "unknown key accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sim.yaml: 'camera.exposure_sec'"), std::string::npos) << e.what();
  }
  try {
    apply_config_text("imu: {rate_hz: fast}\n", "sim.yaml", c);
    FAIL() << "non-numeric rate accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'imu.rate_hz': expected a number"), std::string::npos) << e.what();
  }
  SimulationConfig bad = default_simulation_config();
  bad.trajectory = "no/such/trajectory.txt";
  EXPECT_ANY_THROW(Simulator{bad});
  SimulationConfig bad_profile = default_simulation_config();
  bad_profile.profile = "drone";
  try {
    Simulator sim(bad_profile);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("corridor, yard, handheld"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace vio::tools
