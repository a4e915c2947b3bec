#pragma once
// Shared helpers of the replay tests: a self-deleting temp folder, file writing, the shared-data
// path and a small synthetic EuRoC recording written with EurocWriter.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "vio/drivers/replay/euroc_writer.hpp"

namespace vio::drivers::test {

// VIO_SHARED_DATA_DIR comes from CMake as ${PROJECT_SOURCE_DIR}/../shared/data.
inline std::filesystem::path shared_data() { return std::filesystem::path(VIO_SHARED_DATA_DIR); }
inline std::filesystem::path euroc_micro() { return shared_data() / "euroc_micro_v101"; }

#define VIO_REQUIRE_EUROC_MICRO()                                                                       \
  do {                                                                                                  \
    if (!std::filesystem::is_directory(::vio::drivers::test::euroc_micro() / "mav0")) {                 \
      GTEST_SKIP() << "real EuRoC excerpt not found at " << ::vio::drivers::test::euroc_micro()         \
                   << " (expected ../shared/data/euroc_micro_v101 beside the source root)";             \
    }                                                                                                   \
  } while (0)

class TempDir {
 public:
  TempDir() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "vio_replay_test_XXXXXX").string();
    if (::mkdtemp(tmpl.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    path_ = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

inline void write_file(const std::filesystem::path& p, const std::string& text) {
  std::filesystem::create_directories(p.parent_path());
  std::ofstream out(p, std::ios::binary);
  out << text;
}

inline std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::string s;
  std::getline(in, s, '\0');
  return s;
}

// A deterministic test image: every pixel depends on t and position, so frames are distinct.
inline cv::Mat synthetic_image(int width, int height, int64_t t_ns) {
  cv::Mat img(height, width, CV_8UC1);
  for (int r = 0; r < height; ++r) {
    for (int c = 0; c < width; ++c) {
      img.at<uint8_t>(r, c) = static_cast<uint8_t>((r * 7 + c * 3 + t_ns / 1'000'000) & 0xFF);
    }
  }
  return img;
}

struct SyntheticSpec {
  int64_t t0_ns = 1'000'000'000'000;
  double duration_s = 2.0;
  double imu_rate_hz = 200.0;
  double cam_rate_hz = 20.0;
  int width = 64;
  int height = 48;
};

// Writes a small EuRoC recording (cam0 + imu0) with EurocWriter; returns the dataset folder.
inline std::filesystem::path write_synthetic(const std::filesystem::path& folder, const SyntheticSpec& spec = {}) {
  EurocWriterLayout layout;
  EurocCameraYaml cam;
  cam.info = {spec.width, spec.height, spec.cam_rate_hz};
  cam.intrinsics = {50.0, 50.0, spec.width / 2.0, spec.height / 2.0};
  layout.cameras.push_back(cam);
  layout.imu.info.rate_hz = spec.imu_rate_hz;
  auto w = EurocWriter::create(folder, layout);
  const auto imu_period = static_cast<int64_t>(std::llround(1e9 / spec.imu_rate_hz));
  const auto cam_period = static_cast<int64_t>(std::llround(1e9 / spec.cam_rate_hz));
  const auto end = spec.t0_ns + static_cast<int64_t>(spec.duration_s * 1e9);
  for (int64_t t = spec.t0_ns; t < end; t += imu_period) {
    const double s = static_cast<double>(t - spec.t0_ns) * 1e-9;
    w->write_imu(EurocImuRow{t, {0.1 * std::sin(s), 0.2, -0.3}, {0.5, std::cos(s), 9.81}});
  }
  for (int64_t t = spec.t0_ns; t < end; t += cam_period) w->write_image(0, t, synthetic_image(spec.width, spec.height, t));
  return folder;
}

}  // namespace vio::drivers::test
