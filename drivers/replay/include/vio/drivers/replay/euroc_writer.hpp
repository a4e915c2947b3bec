#pragma once
// Writes a recording in the EuRoC/ASL layout that EurocDataset reads back: mav0/{cam0,cam1,imu0,
// state_groundtruth_estimate0}/ with sensor.yaml, data.csv and camN/data/<t_ns>.png. Used by the
// simulator and the on-board recorder.
//
// Crash safety (a recording may end with the power or a kill): CSV files are append-only and each
// row is flushed to the kernel as soon as it is written, so a killed process loses nothing already
// written (call sync() for power-loss durability). An image is encoded to "<name>.tmp", then renamed
// to its final name (rename is atomic on POSIX), and only then is its CSV row appended — so every
// row on disk has a complete image, and a reader never sees a half-written PNG.
//
// Not real-time: it allocates and does blocking file I/O. Run it on a logging thread fed by a queue.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "vio/drivers/replay/euroc_rows.hpp"
#include "vio/drivers/replay/euroc_sensor_yaml.hpp"

namespace vio::drivers {

struct EurocWriterLayout {
  std::vector<EurocCameraYaml> cameras;  // cam0, cam1, ... (at least one)
  EurocImuYaml imu;
  bool groundtruth = false;              // write state_groundtruth_estimate0/
};

struct EurocWriterOptions {
  // Fault injection, for producing faulty datasets on purpose (vio-sim --faults dup_ts/ooo_ts/jump_ts)
  // and never for a recording: false (default) refuses a timestamp that does not increase strictly;
  // true writes duplicate, out-of-order and jumping timestamps as given (negative ones stay refused).
  // An image whose "<t_ns>.png" already exists is then stored as "<t_ns>-<n>.png" (n = images
  // written to that camera so far), so no image already written is ever replaced.
  bool allow_unordered_timestamps = false;
};

class EurocWriter {
 public:
  // Creates <folder>/mav0/... and writes every sensor.yaml and CSV header. Refuses (EurocFormatError)
  // a folder whose mav0/ already holds data, so a recording is never overwritten.
  static std::unique_ptr<EurocWriter> create(const std::filesystem::path& folder, const EurocWriterLayout& layout,
                                             const EurocWriterOptions& options = {});

  EurocWriter(const EurocWriter&) = delete;
  EurocWriter& operator=(const EurocWriter&) = delete;
  ~EurocWriter();

  // Each stream's timestamps must increase strictly (what the reader requires); a violation throws
  // EurocFormatError and writes nothing (unless options.allow_unordered_timestamps).
  void write_imu(const EurocImuRow& row);
  // `image` must be CV_8UC1 or CV_16UC1 of the camera's resolution; it is stored losslessly as PNG.
  void write_image(std::size_t camera, int64_t t_ns, const cv::Mat& image);
  void write_groundtruth(const EurocGroundTruthRow& row);

  // fsync()s every CSV file (and the image folders) for durability across power loss.
  void sync();

  const std::filesystem::path& mav0() const { return mav0_; }

 private:
  struct Stream {
    std::filesystem::path csv;
    std::FILE* file = nullptr;
    std::optional<int64_t> last_t_ns;
    std::size_t rows = 0;
  };
  EurocWriter() = default;
  static void open_stream(Stream& s, const std::filesystem::path& csv, std::string_view header);
  void check_order(const Stream& s, int64_t t_ns) const;
  static void append(Stream& s, const std::string& line);

  std::filesystem::path mav0_;
  EurocWriterOptions options_;
  std::vector<EurocCameraInfo> camera_info_;
  std::vector<Stream> cameras_;
  Stream imu_;
  std::optional<Stream> groundtruth_;
};

}  // namespace vio::drivers
