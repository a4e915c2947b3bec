// EurocDataset on the real EuRoC V1_01 excerpt, and its error messages on crafted bad datasets.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include <opencv2/imgcodecs.hpp>

#include "replay_test_support.hpp"
#include "vio/drivers/replay/euroc_dataset.hpp"
#include "vio/drivers/replay/euroc_format_error.hpp"
#include "vio/drivers/replay/euroc_sensor_yaml.hpp"

namespace vio::drivers {
namespace {
namespace fs = std::filesystem;
using test::TempDir;
using test::write_file;

std::string open_error(const fs::path& folder, const EurocDatasetOptions& opt = {}) {
  try {
    (void)EurocDataset::open(folder, opt);
  } catch (const EurocFormatError& e) {
    return e.what();
  }
  return "<no error>";
}

TEST(ReplayEurocDataset, RealMicroV101) {
  VIO_REQUIRE_EUROC_MICRO();
  const EurocDataset ds = EurocDataset::open(test::euroc_micro());
  ASSERT_EQ(ds.camera_count(), 2U);
  EXPECT_EQ(ds.cam0().frames().size(), 95U);
  EXPECT_EQ(ds.cam0().missing_images(), 0U);
  EXPECT_EQ(ds.cam0().info().width_px, 752);
  EXPECT_EQ(ds.cam0().info().height_px, 480);
  EXPECT_EQ(ds.cam0().info().rate_hz, 20.0);
  EXPECT_EQ(ds.imu().size(), 29120U);
  EXPECT_EQ(ds.imu_info().rate_hz, 200.0);
  // Rate from the timestamps themselves, not only the yaml.
  const double span_s = static_cast<double>(ds.imu().back().t_ns - ds.imu().front().t_ns) * 1e-9;
  const double rate_hz = static_cast<double>(ds.imu().size() - 1) / span_s;
  EXPECT_NEAR(rate_hz, 200.0, 1.0);
  // cam1/data.csv lists 99 frames, 4 without a PNG: skipped and counted with a warning each.
  ASSERT_NE(ds.cam1(), nullptr);
  EXPECT_EQ(ds.cam1()->frames().size(), 95U);
  EXPECT_EQ(ds.cam1()->missing_images(), 4U);
  EXPECT_EQ(ds.cam1()->csv_report().warnings.size(), 4U);
  EXPECT_NE(ds.cam1()->csv_report().warnings[0].find("does not exist"), std::string::npos);
  // First row of the real files.
  EXPECT_EQ(ds.cam0().frames().front().t_ns, 1403715273262142976);
  EXPECT_EQ(ds.imu().front().gyro_rps[0], -0.0020943951023931952);
  EXPECT_EQ(ds.imu().front().accel_mps2[0], 9.0874956666666655);
  EXPECT_FALSE(ds.groundtruth().has_value());  // the GT csv is not in the excerpt
  // An image decodes to the declared size.
  const cv::Mat img = ds.cam0().load_image(0);
  EXPECT_EQ(img.cols, 752);
  EXPECT_EQ(img.rows, 480);
  EXPECT_EQ(img.type(), CV_8UC1);
}

TEST(ReplayEurocDataset, OpensMav0ItselfToo) {
  VIO_REQUIRE_EUROC_MICRO();
  const EurocDataset ds = EurocDataset::open(test::euroc_micro() / "mav0");
  EXPECT_EQ(ds.cam0().frames().size(), 95U);
}

TEST(ReplayEurocDataset, MergedStreamIsTimeOrdered) {
  VIO_REQUIRE_EUROC_MICRO();
  const EurocDataset ds = EurocDataset::open(test::euroc_micro());
  EurocEventMerger merger(ds);
  EurocEvent e;
  std::size_t imu = 0;
  std::size_t images[2] = {0, 0};
  int64_t last_t = INT64_MIN;
  bool last_was_image = false;
  while (merger.next(e)) {
    ASSERT_GE(e.t_ns, last_t);
    if (e.t_ns == last_t && e.kind == EurocEvent::Kind::imu) {
      EXPECT_FALSE(last_was_image) << "an IMU sample at the same time as an image must come first";
    }
    if (e.kind == EurocEvent::Kind::imu) {
      EXPECT_EQ(e.index, imu++);
    } else {
      ASSERT_LT(e.camera, 2U);
      EXPECT_EQ(e.index, images[e.camera]++);
    }
    last_t = e.t_ns;
    last_was_image = e.kind == EurocEvent::Kind::image;
  }
  EXPECT_EQ(imu, 29120U);
  EXPECT_EQ(images[0], 95U);
  EXPECT_EQ(images[1], 95U);
}

// A minimal valid dataset in a temp folder, to be broken one piece at a time.
class ReplayEurocBadDataset : public ::testing::Test {
 protected:
  void SetUp() override {
    test::write_synthetic(dir_.path() / "seq", test::SyntheticSpec{1'000'000'000, 0.3, 200.0, 20.0, 32, 24});
  }
  fs::path seq() const { return dir_.path() / "seq"; }
  fs::path mav0() const { return seq() / "mav0"; }
  TempDir dir_;
};

TEST_F(ReplayEurocBadDataset, ValidOneOpens) {
  const EurocDataset ds = EurocDataset::open(seq());
  EXPECT_EQ(ds.cam0().frames().size(), 6U);
  EXPECT_EQ(ds.imu().size(), 60U);
  EXPECT_EQ(ds.cam1(), nullptr);
}

TEST_F(ReplayEurocBadDataset, MissingFolder) {
  const std::string msg = open_error(dir_.path() / "nope");
  EXPECT_NE(msg.find("dataset '"), std::string::npos) << msg;
  EXPECT_NE(msg.find("nope': folder does not exist"), std::string::npos) << msg;
}

TEST_F(ReplayEurocBadDataset, MissingImuCsv) {
  fs::remove(mav0() / "imu0" / "data.csv");
  const std::string msg = open_error(seq());
  EXPECT_NE(msg.find("dataset '" + seq().string() + "': no mav0/imu0/data.csv"), std::string::npos) << msg;
}

TEST_F(ReplayEurocBadDataset, EmptyFolderNamesImuCsv) {
  fs::create_directories(dir_.path() / "empty");
  const std::string msg = open_error(dir_.path() / "empty");
  EXPECT_NE(msg.find("no mav0/imu0/data.csv"), std::string::npos) << msg;
}

TEST_F(ReplayEurocBadDataset, MissingCam0) {
  fs::remove_all(mav0() / "cam0");
  const std::string msg = open_error(seq());
  EXPECT_NE(msg.find("no mav0/cam0/data.csv"), std::string::npos) << msg;
}

TEST_F(ReplayEurocBadDataset, BadImuRow) {
  std::string text = test::read_file(mav0() / "imu0" / "data.csv");
  text += "1300000000,0.1,0.2\n";  // line 62: header + 60 rows + this
  write_file(mav0() / "imu0" / "data.csv", text);
  const std::string msg = open_error(seq());
  EXPECT_NE(msg.find((mav0() / "imu0" / "data.csv").string() + ":62: found 3"), std::string::npos) << msg;
}

TEST_F(ReplayEurocBadDataset, NonMonotonicImu) {
  std::string text = test::read_file(mav0() / "imu0" / "data.csv");
  text += "1000000001,0,0,0,0,0,0\n";
  write_file(mav0() / "imu0" / "data.csv", text);
  const std::string msg = open_error(seq());
  EXPECT_NE(msg.find("data.csv:62: timestamp 1000000001 is earlier than"), std::string::npos) << msg;
  // With the option the row is skipped and counted instead.
  EurocDatasetOptions opt;
  opt.csv.on_bad_timestamp = EurocBadTimestamp::skip;
  const EurocDataset ds = EurocDataset::open(seq(), opt);
  EXPECT_EQ(ds.imu().size(), 60U);
  EXPECT_EQ(ds.imu_csv_report().skipped_non_monotonic, 1U);
}

TEST_F(ReplayEurocBadDataset, DuplicateCameraTimestamp) {
  std::string text = test::read_file(mav0() / "cam0" / "data.csv");
  const auto last_line_start = text.rfind('\n', text.size() - 2) + 1;
  text += text.substr(last_line_start);  // repeat the last row
  write_file(mav0() / "cam0" / "data.csv", text);
  const std::string msg = open_error(seq());
  EXPECT_NE(msg.find("cam0/data.csv:8: duplicate timestamp"), std::string::npos) << msg;
  EXPECT_NE(msg.find("(also on line 7)"), std::string::npos) << msg;
  EurocDatasetOptions opt;
  opt.csv.on_bad_timestamp = EurocBadTimestamp::skip;
  const EurocDataset ds = EurocDataset::open(seq(), opt);
  EXPECT_EQ(ds.cam0().frames().size(), 6U);
  EXPECT_EQ(ds.cam0().csv_report().skipped_duplicate, 1U);
}

TEST_F(ReplayEurocBadDataset, MissingImageIsSkippedAndCounted) {
  const EurocDataset before = EurocDataset::open(seq());
  fs::remove(before.cam0().image_path(2));
  const EurocDataset ds = EurocDataset::open(seq());
  EXPECT_EQ(ds.cam0().frames().size(), 5U);
  EXPECT_EQ(ds.cam0().missing_images(), 1U);
  ASSERT_EQ(ds.cam0().csv_report().warnings.size(), 1U);
  EXPECT_NE(ds.cam0().csv_report().warnings[0].find(before.cam0().frames()[2].filename), std::string::npos);
}

TEST_F(ReplayEurocBadDataset, UndecodablePngNamesTheFile) {
  const EurocDataset ds = EurocDataset::open(seq());
  write_file(ds.cam0().image_path(1), "\x89PNG\r\n\x1a\n this is not really a png");
  try {
    (void)ds.cam0().load_image(1);
    FAIL() << "expected an error";
  } catch (const EurocFormatError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(ds.cam0().image_path(1).string()), std::string::npos) << msg;
    EXPECT_NE(msg.find("cannot decode"), std::string::npos) << msg;
  }
}

TEST_F(ReplayEurocBadDataset, WrongImageSizeNamesFileAndResolution) {
  const EurocDataset ds = EurocDataset::open(seq());
  ASSERT_TRUE(cv::imwrite(ds.cam0().image_path(3).string(), test::synthetic_image(40, 24, 0)));
  try {
    (void)ds.cam0().load_image(3);
    FAIL() << "expected an error";
  } catch (const EurocFormatError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(ds.cam0().image_path(3).string()), std::string::npos) << msg;
    EXPECT_NE(msg.find("image is 40x24; expected 32x24"), std::string::npos) << msg;
    EXPECT_NE(msg.find("sensor.yaml"), std::string::npos) << msg;
  }
}

TEST_F(ReplayEurocBadDataset, BadSensorYamlNamesField) {
  write_file(mav0() / "cam0" / "sensor.yaml", "%YAML:1.0\nsensor_type: camera\nrate_hz: 20\nresolution: [752]\n");
  std::string msg = open_error(seq());
  EXPECT_NE(msg.find("cam0/sensor.yaml': field 'resolution' is not valid; expected a list of 2"), std::string::npos)
      << msg;
  write_file(mav0() / "cam0" / "sensor.yaml", "sensor_type: camera\nresolution: [752, 480]\n");
  msg = open_error(seq());
  EXPECT_NE(msg.find("field 'rate_hz' is missing"), std::string::npos) << msg;
  write_file(mav0() / "imu0" / "sensor.yaml", "rate_hz: [200\n");
  msg = open_error(seq());
  EXPECT_NE(msg.find("imu0/sensor.yaml': line "), std::string::npos) << msg;
  EXPECT_NE(msg.find("not valid YAML"), std::string::npos) << msg;
}

TEST(ReplayEurocSensorYaml, ReadsRealFilesAndRejectsWrongType) {
  VIO_REQUIRE_EUROC_MICRO();
  const std::string cam = test::read_file(test::euroc_micro() / "mav0" / "cam0" / "sensor.yaml");
  const EurocCameraInfo info = parse_euroc_camera_yaml(cam, "cam0/sensor.yaml");
  EXPECT_EQ(info.width_px, 752);
  EXPECT_EQ(info.height_px, 480);
  EXPECT_EQ(info.rate_hz, 20.0);
  try {
    (void)parse_euroc_imu_yaml(cam, "cam0/sensor.yaml");
    FAIL() << "a camera yaml must not pass as an IMU yaml";
  } catch (const EurocFormatError& e) {
    EXPECT_NE(std::string(e.what()).find("field 'sensor_type' is 'camera'; expected 'imu'"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace vio::drivers
