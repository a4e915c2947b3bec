#include "vio/drivers/replay/euroc_dataset.hpp"

#include <cstring>
#include <fstream>
#include <system_error>
#include <utility>

#include <opencv2/imgcodecs.hpp>

#include "vio/drivers/replay/euroc_format_error.hpp"

namespace vio::drivers {
namespace fs = std::filesystem;

namespace {

bool is_file(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

bool is_dir(const fs::path& p) {
  std::error_code ec;
  return fs::is_directory(p, ec);
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw EurocFormatError("'" + path.string() + "': cannot open for reading");
  const std::streamoff size = in.tellg();
  if (size < 0) throw EurocFormatError("'" + path.string() + "': cannot determine the file size");
  std::string text(static_cast<std::size_t>(size), '\0');
  in.seekg(0);
  if (!in.read(text.data(), size)) throw EurocFormatError("'" + path.string() + "': read error");
  return text;
}

std::string dataset_error(const fs::path& folder, const std::string& what) {
  return "dataset '" + folder.string() + "': " + what;
}

EurocCamera open_camera(const fs::path& folder, const fs::path& mav0, const std::string& name,
                        const EurocDatasetOptions& options) {
  const fs::path dir = mav0 / name;
  const fs::path csv = dir / "data.csv";
  const fs::path yaml = dir / "sensor.yaml";
  if (!is_file(csv)) throw EurocFormatError(dataset_error(folder, "no mav0/" + name + "/data.csv"));
  if (!is_file(yaml)) {
    throw EurocFormatError(dataset_error(folder, "no mav0/" + name + "/sensor.yaml (needed for resolution and rate_hz)"));
  }
  const EurocCameraInfo info = parse_euroc_camera_yaml(read_text(yaml), yaml.string());
  EurocCsvReport report;
  std::vector<EurocImageRow> rows = parse_euroc_image_csv(read_text(csv), csv.string(), options.csv, report);
  std::vector<EurocImageRow> present;
  present.reserve(rows.size());
  std::size_t missing = 0;
  for (EurocImageRow& row : rows) {
    const fs::path image = dir / "data" / row.filename;
    if (is_file(image)) {
      present.push_back(std::move(row));
    } else {
      ++missing;
      // Appended piecewise: g++ 12 -O3 warns falsely (-Wrestrict) on a long "literal" + string chain here.
      std::string message = "'";
      message += csv.string();
      message += "': frame ";
      message += std::to_string(row.t_ns);
      message += " lists '";
      message += row.filename;
      message += "', but '";
      message += image.string();
      message += "' does not exist (frame skipped)";
      report.warn(std::move(message));
    }
  }
  return EurocCamera(name, dir, info, std::move(present), missing, std::move(report));
}

}  // namespace

EurocCamera::EurocCamera(std::string name, fs::path folder, EurocCameraInfo info, std::vector<EurocImageRow> frames,
                         std::size_t missing_images, EurocCsvReport csv_report)
    : name_(std::move(name)),
      folder_(std::move(folder)),
      info_(info),
      frames_(std::move(frames)),
      missing_images_(missing_images),
      csv_report_(std::move(csv_report)) {}

fs::path EurocCamera::image_path(std::size_t k) const { return folder_ / "data" / frames_.at(k).filename; }

cv::Mat EurocCamera::load_image(std::size_t k, EurocImageDecode mode) const {
  const fs::path path = image_path(k);
  cv::Mat image;
  try {
    image = cv::imread(path.string(), mode == EurocImageDecode::grayscale8 ? cv::IMREAD_GRAYSCALE : cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw EurocFormatError("'" + path.string() + "': cannot decode the image (" + e.what() + ")");
  }
  if (image.empty()) {
    throw EurocFormatError("'" + path.string() + "': cannot decode the image; expected a readable PNG (or other "
                           "OpenCV-supported) file");
  }
  if (image.cols != info_.width_px || image.rows != info_.height_px) {
    throw EurocFormatError("'" + path.string() + "': image is " + std::to_string(image.cols) + "x" +
                           std::to_string(image.rows) + "; expected " + std::to_string(info_.width_px) + "x" +
                           std::to_string(info_.height_px) + " (resolution in '" + (folder_ / "sensor.yaml").string() +
                           "')");
  }
  return image;
}

void EurocCamera::load_image_into(std::size_t k, std::span<uint8_t> dst) const {
  const cv::Mat image = load_image(k, EurocImageDecode::grayscale8);
  const auto w = static_cast<std::size_t>(info_.width_px);
  const auto h = static_cast<std::size_t>(info_.height_px);
  if (dst.size() < w * h) {
    throw EurocFormatError("'" + image_path(k).string() + "': destination buffer of " + std::to_string(dst.size()) +
                           " bytes; expected at least " + std::to_string(w * h));
  }
  for (std::size_t r = 0; r < h; ++r) std::memcpy(dst.data() + r * w, image.ptr(static_cast<int>(r)), w);
}

EurocDataset EurocDataset::open(const fs::path& folder, const EurocDatasetOptions& options) {
  if (!is_dir(folder)) throw EurocFormatError(dataset_error(folder, "folder does not exist"));
  EurocDataset ds;
  ds.mav0_ = is_dir(folder / "mav0") ? folder / "mav0" : folder;

  const fs::path imu_csv = ds.mav0_ / "imu0" / "data.csv";
  const fs::path imu_yaml = ds.mav0_ / "imu0" / "sensor.yaml";
  if (!is_file(imu_csv)) throw EurocFormatError(dataset_error(folder, "no mav0/imu0/data.csv"));
  if (!is_file(imu_yaml)) {
    throw EurocFormatError(dataset_error(folder, "no mav0/imu0/sensor.yaml (needed for rate_hz)"));
  }
  ds.imu_info_ = parse_euroc_imu_yaml(read_text(imu_yaml), imu_yaml.string());
  ds.imu_ = parse_euroc_imu_csv(read_text(imu_csv), imu_csv.string(), options.csv, ds.imu_report_);

  ds.cameras_.push_back(open_camera(folder, ds.mav0_, "cam0", options));
  if (is_dir(ds.mav0_ / "cam1")) ds.cameras_.push_back(open_camera(folder, ds.mav0_, "cam1", options));

  // EuRoC ships only the sensor.yaml when ground truth is withheld; data.csv decides.
  const fs::path gt_csv = ds.mav0_ / "state_groundtruth_estimate0" / "data.csv";
  if (is_file(gt_csv)) {
    EurocCsvReport report;
    ds.groundtruth_ = parse_euroc_groundtruth_csv(read_text(gt_csv), gt_csv.string(), options.csv, report);
  }
  return ds;
}

EurocEventMerger::EurocEventMerger(const EurocDataset& dataset)
    : dataset_(&dataset), frame_next_(dataset.camera_count(), 0) {}

bool EurocEventMerger::next(EurocEvent& out) {
  const auto& imu = dataset_->imu();
  bool found = imu_next_ < imu.size();
  bool best_is_imu = found;
  int64_t best_t = found ? imu[imu_next_].t_ns : 0;
  std::size_t best_cam = 0;
  for (std::size_t c = 0; c < frame_next_.size(); ++c) {
    const auto& frames = dataset_->camera(c).frames();
    if (frame_next_[c] >= frames.size()) continue;
    const int64_t t = frames[frame_next_[c]].t_ns;
    // Strictly earlier only: ties keep the IMU (or the lower camera index) first.
    if (!found || t < best_t) {
      found = true;
      best_is_imu = false;
      best_t = t;
      best_cam = c;
    }
  }
  if (!found) return false;
  if (best_is_imu) {
    out = EurocEvent{EurocEvent::Kind::imu, best_t, 0, imu_next_++};
  } else {
    out = EurocEvent{EurocEvent::Kind::image, best_t, best_cam, frame_next_[best_cam]++};
  }
  return true;
}

}  // namespace vio::drivers
