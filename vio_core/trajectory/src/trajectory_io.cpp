#include "vio/core/trajectory/trajectory_io.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <limits>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/SVD>

namespace vio::core {

namespace {

std::string make_message(const std::string& file, std::size_t line, const std::string& message) {
  if (line == 0) {
    return file + ": " + message;
  }
  return file + ": line " + std::to_string(line) + ": " + message;
}

struct Line {
  std::size_t number;      // 1-based
  std::string_view text;   // without the line terminator
};

// Data lines only: blank lines and '#' comment lines are left out.
std::vector<Line> data_lines(std::string_view text) {
  std::vector<Line> lines;
  std::size_t number = 0;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    const std::size_t end = std::min(text.find('\n', pos), text.size());
    std::string_view line = text.substr(pos, end - pos);
    ++number;
    if (!line.empty() && line.back() == '\r') {
      line.remove_suffix(1);
    }
    const std::size_t first = line.find_first_not_of(" \t");
    if (first != std::string_view::npos && line[first] != '#') {
      lines.push_back({number, line});
    }
    if (end == text.size()) {
      break;
    }
    pos = end + 1;
  }
  return lines;
}

struct Fields {
  std::vector<std::string_view> tokens;
  bool has_comma = false;
};

// Splits on whitespace and commas; "a,,b" yields an empty token (reported by the caller).
Fields split_fields(std::string_view line) {
  Fields f;
  std::size_t i = 0;
  const auto is_space = [](char c) { return c == ' ' || c == '\t'; };
  while (i < line.size()) {
    while (i < line.size() && is_space(line[i])) {
      ++i;
    }
    if (i >= line.size()) {
      break;
    }
    std::size_t j = i;
    while (j < line.size() && !is_space(line[j]) && line[j] != ',') {
      ++j;
    }
    std::string_view token = line.substr(i, j - i);
    std::size_t k = j;
    while (k < line.size() && is_space(line[k])) {
      ++k;
    }
    if (k < line.size() && line[k] == ',') {
      f.has_comma = true;
      f.tokens.push_back(token);
      i = k + 1;
      // A trailing comma at the end of the line ends the record.
      std::size_t rest = i;
      while (rest < line.size() && is_space(line[rest])) {
        ++rest;
      }
      if (rest >= line.size()) {
        break;
      }
      continue;
    }
    f.tokens.push_back(token);
    i = k;
  }
  return f;
}

bool looks_like_integer(std::string_view token) {
  if (token.empty()) {
    return false;
  }
  return std::all_of(token.begin(), token.end(), [](char c) { return c >= '0' && c <= '9'; });
}

class LineParser {
 public:
  LineParser(const std::string& file, std::size_t line) : file_(file), line_(line) {}

  [[noreturn]] void fail(const std::string& message) const { throw TrajectoryError(file_, line_, message); }

  double number(std::string_view token, std::string_view field) const {
    double value = 0.0;
    const char* begin = token.data();
    const char* end = token.data() + token.size();
    if (!token.empty() && *begin == '+') {
      ++begin;
    }
    const auto [ptr, ec] = std::from_chars(begin, end, value);
    if (token.empty() || ec != std::errc{} || ptr != end || !std::isfinite(value)) {
      fail("field '" + std::string(field) + "': expected a finite number, got '" + std::string(token) + "'");
    }
    return value;
  }

  // Seconds (decimal or scientific) to integer ns. long double keeps ~0.1 ns at 1e9 s.
  int64_t seconds_to_ns(std::string_view token) const {
    long double value = 0.0L;
    const char* begin = token.data();
    const char* end = token.data() + token.size();
    const auto [ptr, ec] = std::from_chars(begin, end, value);
    constexpr long double kMaxS = static_cast<long double>(kMaxAbsTimestampNs) * 1e-9L;
    if (token.empty() || ec != std::errc{} || ptr != end || !std::isfinite(value) || value > kMaxS ||
        value < -kMaxS) {
      fail("field 't': expected a timestamp in seconds, got '" + std::string(token) + "'");
    }
    return static_cast<int64_t>(std::llround(value * 1.0e9L));
  }

  int64_t integer_ns(std::string_view token) const {
    int64_t value = 0;
    const char* end = token.data() + token.size();
    const auto [ptr, ec] = std::from_chars(token.data(), end, value);
    if (token.empty() || ec != std::errc{} || ptr != end || value > kMaxAbsTimestampNs || value < -kMaxAbsTimestampNs) {
      fail("field 'timestamp': expected an integer timestamp in nanoseconds, got '" + std::string(token) + "'");
    }
    return value;
  }

  Eigen::Quaterniond unit_quaternion(double w, double x, double y, double z) const {
    Eigen::Quaterniond q(w, x, y, z);
    const double norm = q.norm();
    if (!(std::abs(norm - 1.0) <= kQuaternionNormTolerance)) {
      std::ostringstream s;
      s << "quaternion (x y z w) = (" << x << " " << y << " " << z << " " << w << ") has norm " << norm
        << ", expected 1 (tolerance " << kQuaternionNormTolerance << ")";
      fail(s.str());
    }
    q.coeffs() /= norm;
    return q;
  }

  Eigen::Quaterniond rotation_matrix(const Eigen::Matrix3d& R) const {
    const double off = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    const double det = R.determinant();
    if (!(off <= kRotationOrthonormalityTolerance) || !(det > 0.0)) {
      std::ostringstream s;
      s << "expected a rotation matrix in columns 1-3, 5-7, 9-11 (max |R^T R - I| = " << off
        << ", det = " << det << ", tolerance " << kRotationOrthonormalityTolerance << ")";
      fail(s.str());
    }
    // Nearest rotation (Frobenius norm): R = U Vᵀ of the SVD; files carry ~7 digits.
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Eigen::Matrix3d R_so3 = svd.matrixU() * svd.matrixV().transpose();
    Eigen::Quaterniond q(R_so3);
    q.normalize();
    return q;
  }

 private:
  const std::string& file_;
  std::size_t line_;
};

struct FormatSpec {
  std::size_t min_fields;
  const char* expected;
};

FormatSpec spec(TrajectoryFormat format) {
  switch (format) {
    case TrajectoryFormat::kTum:
      return {8, "8 numbers (t x y z qx qy qz qw)"};
    case TrajectoryFormat::kEuroc:
      return {8, "at least 8 numbers (timestamp[ns], p_x, p_y, p_z, q_w, q_x, q_y, q_z, ...)"};
    case TrajectoryFormat::kKitti:
      return {12, "12 numbers (3x4 row-major pose r11 r12 r13 tx r21 r22 r23 ty r31 r32 r33 tz)"};
  }
  return {8, ""};
}

std::string extension_of(std::string_view name) {
  const std::size_t dot = name.rfind('.');
  const std::size_t slash = name.find_last_of("/\\");
  if (dot == std::string_view::npos || (slash != std::string_view::npos && dot < slash)) {
    return {};
  }
  std::string ext(name.substr(dot + 1));
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

bool has_euroc_header(std::string_view text) {
  // The first comment line of an EuRoC state file names its columns.
  const std::size_t end = std::min(text.find('\n'), text.size());
  const std::string_view first = text.substr(0, end);
  return first.find('#') != std::string_view::npos &&
         (first.find("q_RS_w") != std::string_view::npos || first.find("p_RS_R_x") != std::string_view::npos);
}

std::string ns_to_seconds_text(int64_t t_ns) {
  // Exact decimal seconds from integer ns (no floating-point rounding).
  const bool negative = t_ns < 0;
  const uint64_t magnitude = negative ? static_cast<uint64_t>(-(t_ns + 1)) + 1U : static_cast<uint64_t>(t_ns);
  std::ostringstream s;
  s << (negative ? "-" : "") << magnitude / 1000000000U << '.' << std::setw(9) << std::setfill('0')
    << magnitude % 1000000000U;
  return s.str();
}

}  // namespace

std::string_view to_string(TrajectoryFormat format) {
  switch (format) {
    case TrajectoryFormat::kTum:
      return "tum";
    case TrajectoryFormat::kEuroc:
      return "euroc";
    case TrajectoryFormat::kKitti:
      return "kitti";
  }
  return "unknown";
}

std::optional<TrajectoryFormat> trajectory_format_from_string(std::string_view name) {
  if (name == "tum") return TrajectoryFormat::kTum;
  if (name == "euroc") return TrajectoryFormat::kEuroc;
  if (name == "kitti") return TrajectoryFormat::kKitti;
  return std::nullopt;
}

TrajectoryError::TrajectoryError(std::string file, std::size_t line, const std::string& message)
    : std::runtime_error(make_message(file, line, message)), file_(std::move(file)), line_(line) {}

TrajectoryFormat detect_trajectory_format(std::string_view text, std::string_view name) {
  const std::string file(name);
  if (has_euroc_header(text)) {
    return TrajectoryFormat::kEuroc;
  }
  const std::vector<Line> lines = data_lines(text);
  if (lines.empty()) {
    throw TrajectoryError(file, 0, "no data lines (only blank lines or '#' comments); expected poses in TUM, EuRoC or KITTI format");
  }
  const Fields f = split_fields(lines.front().text);
  const std::size_t n = f.tokens.size();
  const std::string ext = extension_of(name);
  // Integer nanosecond stamps (>= 13 digits, i.e. after 1973) are EuRoC's mark.
  const bool ns_stamp = looks_like_integer(f.tokens.front()) && f.tokens.front().size() >= 13;
  if (n >= 8 && ns_stamp) {
    return TrajectoryFormat::kEuroc;
  }
  if (n == 12 && ext != "csv") {
    return TrajectoryFormat::kKitti;
  }
  if (n >= 8) {
    return (ext == "csv" && looks_like_integer(f.tokens.front())) ? TrajectoryFormat::kEuroc : TrajectoryFormat::kTum;
  }
  throw TrajectoryError(file, lines.front().number,
                        "cannot detect the format: expected 8 numbers (TUM: t x y z qx qy qz qw), 12 (KITTI 3x4 pose) "
                        "or >= 8 with integer ns timestamps (EuRoC), got " + std::to_string(n));
}

Trajectory parse_trajectory(std::string_view text, std::string_view name, std::optional<TrajectoryFormat> format) {
  const std::string file(name);
  const TrajectoryFormat fmt = format ? *format : detect_trajectory_format(text, name);
  const FormatSpec sp = spec(fmt);
  const std::vector<Line> lines = data_lines(text);
  if (lines.empty()) {
    throw TrajectoryError(file, 0, std::string("no data lines; expected ") + sp.expected + " per line");
  }

  Trajectory traj;
  traj.has_timestamps = fmt != TrajectoryFormat::kKitti;
  traj.poses.reserve(lines.size());
  std::size_t fields_per_line = 0;
  std::size_t previous_line = 0;

  for (const Line& line : lines) {
    const LineParser p(file, line.number);
    const Fields f = split_fields(line.text);
    const std::size_t n = f.tokens.size();
    const bool count_ok = fmt == TrajectoryFormat::kEuroc ? n >= sp.min_fields : n == sp.min_fields;
    if (!count_ok && !(fmt == TrajectoryFormat::kTum && fields_per_line == 0 && n > sp.min_fields)) {
      p.fail(std::string("expected ") + sp.expected + ", got " + std::to_string(n));
    }
    if (fields_per_line == 0) {
      // TUM files with extra columns (e.g. OpenVINS' pose covariances) are accepted if consistent.
      fields_per_line = n;
    } else if (n != fields_per_line) {
      p.fail("expected " + std::to_string(fields_per_line) + " numbers like the first data line (line " +
             std::to_string(lines.front().number) + "), got " + std::to_string(n));
    }
    for (std::size_t k = 0; k < n; ++k) {
      if (f.tokens[k].empty()) {
        p.fail("field " + std::to_string(k + 1) + " is empty (two separators in a row)");
      }
    }

    StampedPose pose;
    switch (fmt) {
      case TrajectoryFormat::kTum: {
        static constexpr const char* kNames[] = {"t", "x", "y", "z", "qx", "qy", "qz", "qw"};
        pose.t_ns = p.seconds_to_ns(f.tokens[0]);
        double v[8] = {};
        for (std::size_t k = 1; k < 8; ++k) {
          v[k] = p.number(f.tokens[k], kNames[k]);
        }
        for (std::size_t k = 8; k < n; ++k) {
          (void)p.number(f.tokens[k], "extra column");
        }
        pose.position_m = Eigen::Vector3d(v[1], v[2], v[3]);
        pose.orientation = p.unit_quaternion(v[7], v[4], v[5], v[6]);
        break;
      }
      case TrajectoryFormat::kEuroc: {
        static constexpr const char* kNames[] = {"timestamp", "p_RS_R_x", "p_RS_R_y", "p_RS_R_z",
                                                 "q_RS_w",    "q_RS_x",   "q_RS_y",   "q_RS_z"};
        pose.t_ns = p.integer_ns(f.tokens[0]);
        double v[8] = {};
        for (std::size_t k = 1; k < 8; ++k) {
          v[k] = p.number(f.tokens[k], kNames[k]);
        }
        for (std::size_t k = 8; k < n; ++k) {
          (void)p.number(f.tokens[k], "column " + std::to_string(k + 1));
        }
        pose.position_m = Eigen::Vector3d(v[1], v[2], v[3]);
        pose.orientation = p.unit_quaternion(v[4], v[5], v[6], v[7]);
        break;
      }
      case TrajectoryFormat::kKitti: {
        double v[12] = {};
        for (std::size_t k = 0; k < 12; ++k) {
          v[k] = p.number(f.tokens[k], "m" + std::to_string(k / 4 + 1) + std::to_string(k % 4 + 1));
        }
        Eigen::Matrix3d R;
        R << v[0], v[1], v[2], v[4], v[5], v[6], v[8], v[9], v[10];
        pose.position_m = Eigen::Vector3d(v[3], v[7], v[11]);
        pose.orientation = p.rotation_matrix(R);
        pose.t_ns = static_cast<int64_t>(traj.poses.size());
        break;
      }
    }

    if (traj.has_timestamps && !traj.poses.empty()) {
      const int64_t previous = traj.poses.back().t_ns;
      if (pose.t_ns < previous) {
        p.fail("timestamp " + ns_to_seconds_text(pose.t_ns) + " s is earlier than " + ns_to_seconds_text(previous) +
               " s on line " + std::to_string(previous_line) + "; expected non-decreasing timestamps");
      }
      if (pose.t_ns == previous) {
        traj.warnings.push_back(make_message(file, line.number,
                                             "duplicate timestamp " + ns_to_seconds_text(pose.t_ns) +
                                                 " s (same as line " + std::to_string(previous_line) +
                                                 "); kept the first pose"));
        continue;
      }
    }
    traj.poses.push_back(pose);
    previous_line = line.number;
  }
  return traj;
}

Trajectory read_trajectory(const std::filesystem::path& path, std::optional<TrajectoryFormat> format,
                           TrajectoryFormat* format_used) {
  const std::string name = path.string();
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw TrajectoryError(name, 0, "cannot open for reading");
  }
  std::ostringstream content;
  content << in.rdbuf();
  if (in.bad()) {
    throw TrajectoryError(name, 0, "read error");
  }
  const std::string text = content.str();
  const TrajectoryFormat fmt = format ? *format : detect_trajectory_format(text, name);
  if (format_used != nullptr) {
    *format_used = fmt;
  }
  return parse_trajectory(text, name, fmt);
}

void write_trajectory(std::ostream& out, const Trajectory& trajectory, TrajectoryFormat format) {
  const auto precision = out.precision(std::numeric_limits<double>::max_digits10);
  switch (format) {
    case TrajectoryFormat::kTum:
      out << "# timestamp[s] tx ty tz qx qy qz qw\n";
      for (const StampedPose& p : trajectory.poses) {
        const Eigen::Quaterniond& q = p.orientation;
        out << ns_to_seconds_text(p.t_ns) << ' ' << p.position_m.x() << ' ' << p.position_m.y() << ' '
            << p.position_m.z() << ' ' << q.x() << ' ' << q.y() << ' ' << q.z() << ' ' << q.w() << '\n';
      }
      break;
    case TrajectoryFormat::kEuroc:
      out << "#timestamp [ns], p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z []\n";
      for (const StampedPose& p : trajectory.poses) {
        const Eigen::Quaterniond& q = p.orientation;
        out << p.t_ns << ',' << p.position_m.x() << ',' << p.position_m.y() << ',' << p.position_m.z() << ','
            << q.w() << ',' << q.x() << ',' << q.y() << ',' << q.z() << '\n';
      }
      break;
    case TrajectoryFormat::kKitti:
      for (const StampedPose& p : trajectory.poses) {
        const Eigen::Matrix3d R = p.orientation.toRotationMatrix();
        for (Eigen::Index r = 0; r < 3; ++r) {
          out << R(r, 0) << ' ' << R(r, 1) << ' ' << R(r, 2) << ' ' << p.position_m(r) << (r == 2 ? '\n' : ' ');
        }
      }
      break;
  }
  out.precision(precision);
}

void write_trajectory(const std::filesystem::path& path, const Trajectory& trajectory, TrajectoryFormat format) {
  std::ofstream out(path, std::ios::binary);
  if (!out) {
    throw TrajectoryError(path.string(), 0, "cannot open for writing");
  }
  write_trajectory(out, trajectory, format);
  out.flush();
  if (!out) {
    throw TrajectoryError(path.string(), 0, "write error");
  }
}

}  // namespace vio::core
