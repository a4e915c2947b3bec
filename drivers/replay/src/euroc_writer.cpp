#include "vio/drivers/replay/euroc_writer.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <system_error>

#include <opencv2/imgcodecs.hpp>

#include "vio/drivers/replay/euroc_csv.hpp"
#include "vio/drivers/replay/euroc_format_error.hpp"

namespace vio::drivers {
namespace fs = std::filesystem;

namespace {

std::string errno_text() { return std::strerror(errno); }

void write_whole_file(const fs::path& path, const void* data, std::size_t size) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw EurocFormatError("'" + path.string() + "': cannot create (" + errno_text() + ")");
  const auto* p = static_cast<const char*>(data);
  std::size_t left = size;
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const std::string why = errno_text();
      ::close(fd);
      throw EurocFormatError("'" + path.string() + "': write failed (" + why + ")");
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  if (::close(fd) != 0) throw EurocFormatError("'" + path.string() + "': close failed (" + errno_text() + ")");
}

void write_text_file(const fs::path& path, const std::string& text) { write_whole_file(path, text.data(), text.size()); }

void make_dirs(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw EurocFormatError("'" + dir.string() + "': cannot create folder (" + ec.message() + ")");
}

void fsync_path(const fs::path& path, bool directory) {
  const int fd = ::open(path.c_str(), (directory ? O_RDONLY | O_DIRECTORY : O_RDONLY) | O_CLOEXEC);
  if (fd < 0) return;
  (void)::fsync(fd);
  ::close(fd);
}

}  // namespace

void EurocWriter::open_stream(Stream& s, const fs::path& csv, std::string_view header) {
  s.csv = csv;
  s.file = std::fopen(csv.c_str(), "wx");  // 'x': never clobber an existing recording
  if (s.file == nullptr) throw EurocFormatError("'" + csv.string() + "': cannot create (" + errno_text() + ")");
  append(s, std::string(header) + "\n");
}

void EurocWriter::check_order(const Stream& s, int64_t t_ns) const {
  if (t_ns < 0) {
    throw EurocFormatError("'" + s.csv.string() + "': timestamp " + std::to_string(t_ns) +
                           " is negative; expected a non-negative number of nanoseconds");
  }
  if (!options_.allow_unordered_timestamps && s.last_t_ns && t_ns <= *s.last_t_ns) {
    throw EurocFormatError("'" + s.csv.string() + "': timestamp " + std::to_string(t_ns) + " is not after the last one (" +
                           std::to_string(*s.last_t_ns) + "); expected strictly increasing timestamps");
  }
}

void EurocWriter::append(Stream& s, const std::string& line) {
  if (std::fputs(line.c_str(), s.file) < 0 || std::fflush(s.file) != 0) {
    throw EurocFormatError("'" + s.csv.string() + "': write failed (" + errno_text() + ")");
  }
}

std::unique_ptr<EurocWriter> EurocWriter::create(const fs::path& folder, const EurocWriterLayout& layout,
                                                 const EurocWriterOptions& options) {
  if (layout.cameras.empty()) {
    throw EurocFormatError("dataset '" + folder.string() + "': writer layout has no camera; expected at least cam0");
  }
  std::unique_ptr<EurocWriter> w(new EurocWriter());
  w->mav0_ = folder / "mav0";
  w->options_ = options;
  std::error_code ec;
  if (fs::exists(w->mav0_ / "imu0" / "data.csv", ec) || fs::exists(w->mav0_ / "cam0" / "data.csv", ec)) {
    throw EurocFormatError("dataset '" + folder.string() +
                           "': mav0/ already holds a recording; expected a new or empty folder");
  }
  make_dirs(w->mav0_ / "imu0");
  write_text_file(w->mav0_ / "imu0" / "sensor.yaml", format_euroc_imu_yaml(layout.imu));
  open_stream(w->imu_, w->mav0_ / "imu0" / "data.csv", kEurocImuCsvHeader);

  w->cameras_.resize(layout.cameras.size());
  for (std::size_t c = 0; c < layout.cameras.size(); ++c) {
    const EurocCameraInfo& info = layout.cameras[c].info;
    if (info.width_px <= 0 || info.height_px <= 0 || !(info.rate_hz > 0.0)) {
      throw EurocFormatError("dataset '" + folder.string() + "': cam" + std::to_string(c) +
                             " layout needs positive width, height and rate_hz");
    }
    const fs::path dir = w->mav0_ / ("cam" + std::to_string(c));
    make_dirs(dir / "data");
    write_text_file(dir / "sensor.yaml", format_euroc_camera_yaml(layout.cameras[c]));
    open_stream(w->cameras_[c], dir / "data.csv", kEurocImageCsvHeader);
    w->camera_info_.push_back(info);
  }
  if (layout.groundtruth) {
    const fs::path dir = w->mav0_ / "state_groundtruth_estimate0";
    make_dirs(dir);
    write_text_file(dir / "sensor.yaml", format_euroc_groundtruth_yaml());
    w->groundtruth_.emplace(Stream{});
    open_stream(*w->groundtruth_, dir / "data.csv", kEurocGroundTruthCsvHeader);
  }
  return w;
}

EurocWriter::~EurocWriter() {
  for (Stream& s : cameras_) {
    if (s.file != nullptr) std::fclose(s.file);
  }
  if (imu_.file != nullptr) std::fclose(imu_.file);
  if (groundtruth_ && groundtruth_->file != nullptr) std::fclose(groundtruth_->file);
}

void EurocWriter::write_imu(const EurocImuRow& row) {
  check_order(imu_, row.t_ns);
  append(imu_, format_euroc_imu_row(row));
  imu_.last_t_ns = row.t_ns;
}

void EurocWriter::write_groundtruth(const EurocGroundTruthRow& row) {
  if (!groundtruth_) {
    throw EurocFormatError("dataset '" + mav0_.string() + "': writer was created without ground truth");
  }
  check_order(*groundtruth_, row.t_ns);
  append(*groundtruth_, format_euroc_groundtruth_row(row));
  groundtruth_->last_t_ns = row.t_ns;
}

void EurocWriter::write_image(std::size_t camera, int64_t t_ns, const cv::Mat& image) {
  if (camera >= cameras_.size()) {
    throw EurocFormatError("dataset '" + mav0_.string() + "': camera " + std::to_string(camera) + " does not exist (" +
                           std::to_string(cameras_.size()) + " configured)");
  }
  Stream& s = cameras_[camera];
  check_order(s, t_ns);
  const EurocCameraInfo& info = camera_info_[camera];
  if (image.cols != info.width_px || image.rows != info.height_px ||
      (image.type() != CV_8UC1 && image.type() != CV_16UC1)) {
    throw EurocFormatError("'" + s.csv.string() + "': image for " + std::to_string(t_ns) + " is " +
                           std::to_string(image.cols) + "x" + std::to_string(image.rows) + " type " +
                           std::to_string(image.type()) + "; expected " + std::to_string(info.width_px) + "x" +
                           std::to_string(info.height_px) + " CV_8UC1 or CV_16UC1");
  }
  std::vector<uchar> png;
  if (!cv::imencode(".png", image, png)) {
    throw EurocFormatError("'" + s.csv.string() + "': PNG encoding failed for " + std::to_string(t_ns));
  }
  std::string name = std::to_string(t_ns) + ".png";
  fs::path final_path = s.csv.parent_path() / "data" / name;
  std::error_code ec;
  if (options_.allow_unordered_timestamps && fs::exists(final_path, ec)) {
    name = std::to_string(t_ns) + "-" + std::to_string(s.rows) + ".png";  // a repeated stamp keeps both images
    final_path = s.csv.parent_path() / "data" / name;
  }
  const fs::path tmp_path = s.csv.parent_path() / "data" / (name + ".tmp");
  write_whole_file(tmp_path, png.data(), png.size());
  if (::rename(tmp_path.c_str(), final_path.c_str()) != 0) {
    throw EurocFormatError("'" + final_path.string() + "': rename from .tmp failed (" + errno_text() + ")");
  }
  append(s, format_euroc_image_row(EurocImageRow{t_ns, name}));
  s.last_t_ns = t_ns;
  ++s.rows;
}

void EurocWriter::sync() {
  const auto sync_stream = [](Stream& s) {
    if (s.file != nullptr) {
      std::fflush(s.file);
      (void)::fsync(::fileno(s.file));
    }
  };
  sync_stream(imu_);
  for (Stream& s : cameras_) {
    sync_stream(s);
    fsync_path(s.csv.parent_path() / "data", true);
  }
  if (groundtruth_) sync_stream(*groundtruth_);
}

}  // namespace vio::drivers
