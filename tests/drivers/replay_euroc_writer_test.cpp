// EurocWriter: writer -> reader round trips are bit-exact, rows hit the disk as they are written,
// an existing recording is never overwritten, and faulty stamps are written only when asked for.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "replay_test_support.hpp"
#include "vio/drivers/replay/euroc_dataset.hpp"
#include "vio/drivers/replay/euroc_format_error.hpp"
#include "vio/drivers/replay/euroc_writer.hpp"

namespace vio::drivers {
namespace {
namespace fs = std::filesystem;
using test::TempDir;

EurocWriterLayout stereo_layout(int w, int h) {
  EurocWriterLayout layout;
  EurocCameraYaml cam;
  cam.info = {w, h, 20.0};
  cam.comment = "sim: camera, with \"quotes\" # and a colon";
  cam.intrinsics = {458.654, 457.296, 367.215, 248.375};
  layout.cameras = {cam, cam};
  layout.imu.info.rate_hz = 200.0;
  layout.imu.gyroscope_noise_density = 1.6968e-04;
  layout.groundtruth = true;
  return layout;
}

TEST(ReplayEurocWriter, RoundTripIsBitExact) {
  TempDir dir;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-50.0, 50.0);
  std::vector<EurocImuRow> imu;
  std::vector<EurocGroundTruthRow> gt;
  std::vector<cv::Mat> images;
  {
    auto w = EurocWriter::create(dir.path(), stereo_layout(40, 30));
    for (int k = 0; k < 500; ++k) {
      EurocImuRow r{1403715273262142976 + k * 5'000'000LL, {u(rng), u(rng), u(rng)}, {u(rng), u(rng), u(rng)}};
      if (k == 3) r.gyro_rps = {std::numeric_limits<double>::denorm_min(), -0.0, 1.0 / 3.0};
      if (k == 4) r.accel_mps2 = {std::numeric_limits<double>::max(), -std::numeric_limits<double>::min(), 1e-300};
      w->write_imu(r);
      imu.push_back(r);
    }
    for (int k = 0; k < 5; ++k) {
      const int64_t t = 1403715273262142976 + k * 50'000'000LL;
      cv::Mat img(30, 40, CV_8UC1);
      cv::randu(img, 0, 256);
      w->write_image(0, t, img);
      w->write_image(1, t, 255 - img);
      images.push_back(img);
      EurocGroundTruthRow g;
      g.t_ns = t;
      g.p_w_i_m = {u(rng), u(rng), u(rng)};
      g.q_w_i_xyzw = {0.1, -0.2, 0.3, std::sqrt(1.0 - 0.14)};
      g.v_w_i_mps = {u(rng), u(rng), u(rng)};
      w->write_groundtruth(g);
      gt.push_back(g);
    }
  }
  const EurocDataset ds = EurocDataset::open(dir.path());
  ASSERT_EQ(ds.imu().size(), imu.size());
  for (std::size_t k = 0; k < imu.size(); ++k) {
    ASSERT_EQ(ds.imu()[k].t_ns, imu[k].t_ns);
    for (std::size_t a = 0; a < 3; ++a) {
      // Compare bit patterns: -0.0 and denormals must survive too.
      ASSERT_EQ(std::signbit(ds.imu()[k].gyro_rps[a]), std::signbit(imu[k].gyro_rps[a]));
      ASSERT_EQ(ds.imu()[k].gyro_rps[a], imu[k].gyro_rps[a]) << k;
      ASSERT_EQ(ds.imu()[k].accel_mps2[a], imu[k].accel_mps2[a]) << k;
    }
  }
  EXPECT_EQ(ds.imu_info().rate_hz, 200.0);
  ASSERT_EQ(ds.camera_count(), 2U);
  EXPECT_EQ(ds.cam0().info().width_px, 40);
  EXPECT_EQ(ds.cam0().info().height_px, 30);
  ASSERT_EQ(ds.cam0().frames().size(), 5U);
  const EurocCamera* cam1 = ds.cam1();
  if (cam1 == nullptr) FAIL() << "no cam1";  // an early return g++ -Wnull-dereference can follow
  ASSERT_EQ(cam1->frames().size(), 5U);
  for (std::size_t k = 0; k < 5; ++k) {
    const cv::Mat a = ds.cam0().load_image(k, EurocImageDecode::unchanged);
    const cv::Mat b = cam1->load_image(k);
    ASSERT_EQ(a.type(), CV_8UC1);
    EXPECT_EQ(cv::countNonZero(a != images[k]), 0) << "cam0 frame " << k;
    EXPECT_EQ(cv::countNonZero(b != (255 - images[k])), 0) << "cam1 frame " << k;
  }
  ASSERT_TRUE(ds.groundtruth().has_value());
  ASSERT_EQ(ds.groundtruth()->size(), gt.size());
  for (std::size_t k = 0; k < gt.size(); ++k) {
    EXPECT_EQ((*ds.groundtruth())[k].p_w_i_m, gt[k].p_w_i_m);
    EXPECT_EQ((*ds.groundtruth())[k].q_w_i_xyzw, gt[k].q_w_i_xyzw);
    EXPECT_EQ((*ds.groundtruth())[k].v_w_i_mps, gt[k].v_w_i_mps);
  }
  // No temp files are left behind.
  for (const auto& e : fs::directory_iterator(ds.cam0().folder() / "data")) {
    EXPECT_EQ(e.path().extension(), ".png") << e.path();
  }
}

TEST(ReplayEurocWriter, SixteenBitImagesRoundTrip) {
  TempDir dir;
  EurocWriterLayout layout = stereo_layout(16, 8);
  layout.cameras.resize(1);
  cv::Mat img(8, 16, CV_16UC1);
  cv::randu(img, 0, 65536);
  {
    auto w = EurocWriter::create(dir.path(), layout);
    w->write_image(0, 100, img);
  }
  const EurocDataset ds = EurocDataset::open(dir.path());
  const cv::Mat back = ds.cam0().load_image(0, EurocImageDecode::unchanged);
  ASSERT_EQ(back.type(), CV_16UC1);
  EXPECT_EQ(cv::countNonZero(back != img), 0);
}

// A recording killed mid-way keeps every row written so far: rows are on disk before the writer is
// closed (checked by opening the dataset while the writer is still alive).
TEST(ReplayEurocWriter, RowsAreOnDiskImmediately) {
  TempDir dir;
  EurocWriterLayout layout = stereo_layout(8, 8);
  layout.cameras.resize(1);
  auto w = EurocWriter::create(dir.path(), layout);
  for (int k = 0; k < 10; ++k) w->write_imu(EurocImuRow{1000 + k, {0.5, 0, 0}, {0, 0, 9.81}});
  w->write_image(0, 1000, cv::Mat(8, 8, CV_8UC1, cv::Scalar(9)));
  const EurocDataset ds = EurocDataset::open(dir.path());
  EXPECT_EQ(ds.imu().size(), 10U);
  ASSERT_EQ(ds.cam0().frames().size(), 1U);
  EXPECT_EQ(ds.cam0().load_image(0).at<uint8_t>(3, 3), 9);
  w->sync();
}

TEST(ReplayEurocWriter, RefusesOutOfOrderRowsAndWrongImages) {
  TempDir dir;
  EurocWriterLayout layout = stereo_layout(8, 8);
  auto w = EurocWriter::create(dir.path(), layout);
  w->write_imu(EurocImuRow{10, {}, {}});
  EXPECT_THROW(w->write_imu(EurocImuRow{10, {}, {}}), EurocFormatError);
  EXPECT_THROW(w->write_imu(EurocImuRow{5, {}, {}}), EurocFormatError);
  EXPECT_THROW(w->write_image(0, 1, cv::Mat(8, 9, CV_8UC1)), EurocFormatError);
  EXPECT_THROW(w->write_image(0, 1, cv::Mat(8, 8, CV_8UC3)), EurocFormatError);
  EXPECT_THROW(w->write_image(2, 1, cv::Mat(8, 8, CV_8UC1)), EurocFormatError);
  const EurocDataset ds = EurocDataset::open(dir.path());
  EXPECT_EQ(ds.imu().size(), 1U);
  EXPECT_EQ(ds.cam0().frames().size(), 0U);
}

std::string open_error(const fs::path& folder) {
  try {
    (void)EurocDataset::open(folder);
  } catch (const EurocFormatError& e) {
    return e.what();
  }
  return "<no error>";
}

TEST(ReplayEurocWriter, FaultInjectionWritesBadStampsThatTheReaderRejectsOrSkips) {
  TempDir dir;
  EurocWriterLayout layout = stereo_layout(8, 8);
  layout.cameras.resize(1);
  EurocWriterOptions options;
  options.allow_unordered_timestamps = true;
  {
    auto w = EurocWriter::create(dir.path(), layout, options);
    // A duplicate (20), a swap (40 before 30), a forward outlier (5000).
    for (const int64_t t : {10, 20, 20, 40, 30, 50, 60, 5000, 70, 80}) w->write_imu(EurocImuRow{t, {}, {0.0, 0.0, 9.81}});
    EXPECT_THROW(w->write_imu(EurocImuRow{-1, {}, {}}), EurocFormatError) << "negative stamps stay refused";
    w->write_image(0, 100, cv::Mat(8, 8, CV_8UC1, cv::Scalar(1)));
    w->write_image(0, 100, cv::Mat(8, 8, CV_8UC1, cv::Scalar(2)));  // same stamp: a second file, not a replacement
    w->write_image(0, 200, cv::Mat(8, 8, CV_8UC1, cv::Scalar(3)));
  }
  const fs::path data = dir.path() / "mav0" / "cam0" / "data";
  EXPECT_TRUE(fs::exists(data / "100.png"));
  EXPECT_TRUE(fs::exists(data / "100-1.png"));

  // Default: refused at the first bad row, named by file and line (header is line 1).
  const std::string msg = open_error(dir.path());
  EXPECT_NE(msg.find("imu0/data.csv:4: duplicate timestamp 20 (also on line 3)"), std::string::npos) << msg;

  EurocDatasetOptions skip;
  skip.csv.on_bad_timestamp = EurocBadTimestamp::skip;
  const EurocDataset ds = EurocDataset::open(dir.path(), skip);
  std::vector<int64_t> t;
  for (const auto& r : ds.imu()) t.push_back(r.t_ns);
  EXPECT_EQ(t, (std::vector<int64_t>{10, 20, 40, 50, 60, 70, 80}));
  EXPECT_EQ(ds.imu_csv_report().skipped_duplicate, 1U);
  EXPECT_EQ(ds.imu_csv_report().skipped_non_monotonic, 1U);
  EXPECT_EQ(ds.imu_csv_report().skipped_forward_jump, 1U);
  ASSERT_EQ(ds.cam0().frames().size(), 2U);
  EXPECT_EQ(ds.cam0().csv_report().skipped_duplicate, 1U);
  EXPECT_EQ(ds.cam0().load_image(0).at<uint8_t>(0, 0), 1) << "the first image of a repeated stamp is kept";
}

TEST(ReplayEurocWriter, NeverOverwritesARecording) {
  TempDir dir;
  const EurocWriterLayout layout = stereo_layout(8, 8);
  { auto w = EurocWriter::create(dir.path(), layout); }
  try {
    (void)EurocWriter::create(dir.path(), layout);
    FAIL() << "expected an error";
  } catch (const EurocFormatError& e) {
    EXPECT_NE(std::string(e.what()).find("already holds a recording"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace vio::drivers
