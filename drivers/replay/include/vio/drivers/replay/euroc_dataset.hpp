#pragma once
// An EuRoC/ASL dataset folder opened for reading: cam0 (required), cam1 (optional), imu0 (required),
// state_groundtruth_estimate0 (optional). CSV rows and sensor.yaml are read at open(); images are
// decoded from disk one at a time on request, so a sequence of any length fits in memory.
//
// Rows whose image file does not exist are skipped and counted, not fatal: real EuRoC V1_01's
// cam1/data.csv lists 4 frames past its last PNG.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "vio/drivers/replay/euroc_csv.hpp"
#include "vio/drivers/replay/euroc_rows.hpp"
#include "vio/drivers/replay/euroc_sensor_yaml.hpp"

namespace vio::drivers {

struct EurocDatasetOptions {
  // Applies to every data.csv of the dataset. csv.on_bad_timestamp = EurocBadTimestamp::skip opens a
  // recording with duplicate / out-of-order / jumping stamps (e.g. vio-sim --faults dup_ts,ooo_ts,
  // jump_ts); the skipped rows are in imu_csv_report() / csv_report() and ReplayImu's stats().rejected.
  EurocCsvOptions csv;
};

enum class EurocImageDecode {
  grayscale8,  // cv::IMREAD_GRAYSCALE: always CV_8UC1 (what the camera driver hands out)
  unchanged,   // cv::IMREAD_UNCHANGED: depth and channels as stored (e.g. 16-bit PNG)
};

class EurocCamera {
 public:
  EurocCamera(std::string name, std::filesystem::path folder, EurocCameraInfo info, std::vector<EurocImageRow> frames,
              std::size_t missing_images, EurocCsvReport csv_report);

  const std::string& name() const { return name_; }                 // "cam0"
  const std::filesystem::path& folder() const { return folder_; }   // .../mav0/cam0
  const EurocCameraInfo& info() const { return info_; }
  // Frames whose image exists, in strictly increasing time.
  const std::vector<EurocImageRow>& frames() const { return frames_; }
  // data.csv rows without an image file (skipped; each has a warning in csv_report()).
  std::size_t missing_images() const { return missing_images_; }
  const EurocCsvReport& csv_report() const { return csv_report_; }

  std::filesystem::path image_path(std::size_t k) const;
  // Decodes frame k and checks its size against `resolution` of sensor.yaml. Throws EurocFormatError
  // naming the image file when it cannot be read/decoded or has the wrong size.
  cv::Mat load_image(std::size_t k, EurocImageDecode mode = EurocImageDecode::grayscale8) const;
  // Same as load_image(k, grayscale8), copied row by row into `dst` (width*height bytes, no padding).
  void load_image_into(std::size_t k, std::span<uint8_t> dst) const;

 private:
  std::string name_;
  std::filesystem::path folder_;
  EurocCameraInfo info_;
  std::vector<EurocImageRow> frames_;
  std::size_t missing_images_ = 0;
  EurocCsvReport csv_report_;
};

class EurocDataset {
 public:
  // `folder` is the folder containing mav0/, or mav0 itself. Throws EurocFormatError, e.g.
  // "dataset 'X': no mav0/imu0/data.csv".
  static EurocDataset open(const std::filesystem::path& folder, const EurocDatasetOptions& options = {});

  const std::filesystem::path& mav0() const { return mav0_; }
  std::size_t camera_count() const { return cameras_.size(); }  // 1 (cam0) or 2 (cam0, cam1)
  const EurocCamera& camera(std::size_t i) const { return cameras_.at(i); }
  const EurocCamera& cam0() const { return cameras_.front(); }
  const EurocCamera* cam1() const { return cameras_.size() > 1 ? &cameras_[1] : nullptr; }

  const EurocImuInfo& imu_info() const { return imu_info_; }
  const std::vector<EurocImuRow>& imu() const { return imu_; }
  const EurocCsvReport& imu_csv_report() const { return imu_report_; }

  // state_groundtruth_estimate0/data.csv, when present.
  const std::optional<std::vector<EurocGroundTruthRow>>& groundtruth() const { return groundtruth_; }

 private:
  EurocDataset() = default;
  std::filesystem::path mav0_;
  std::vector<EurocCamera> cameras_;
  EurocImuInfo imu_info_;
  std::vector<EurocImuRow> imu_;
  EurocCsvReport imu_report_;
  std::optional<std::vector<EurocGroundTruthRow>> groundtruth_;
};

// One event of the merged stream: IMU row `index`, or frame `index` of camera `camera`.
struct EurocEvent {
  enum class Kind : uint8_t { imu, image };
  Kind kind = Kind::imu;
  int64_t t_ns = 0;
  std::size_t camera = 0;  // valid for Kind::image
  std::size_t index = 0;
};

// Merges IMU rows and the frames of every camera by time, for offline tools. At equal timestamps the
// IMU comes first, then cam0, then cam1 — the order a filter wants (propagate to t, then update).
// Images are not decoded here; call dataset.camera(e.camera).load_image(e.index).
class EurocEventMerger {
 public:
  explicit EurocEventMerger(const EurocDataset& dataset);
  bool next(EurocEvent& out);  // false at the end

 private:
  const EurocDataset* dataset_;
  std::size_t imu_next_ = 0;
  std::vector<std::size_t> frame_next_;
};

}  // namespace vio::drivers
