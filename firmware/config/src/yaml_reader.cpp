#include "yaml_reader.hpp"

#include <cmath>
#include <cstdio>
#include <exception>
#include <fstream>
#include <limits>

#include <Eigen/SVD>

namespace vio::firmware::detail {
namespace {

int line_of(const YAML::Node& n) {
  try {
    if (!n.IsDefined()) return 0;
    const YAML::Mark m = n.Mark();
    return m.line >= 0 ? m.line + 1 : 0;
  } catch (const std::exception&) {
    return 0;
  }
}

// Short printable rendering of a scalar for messages (bounded length, control bytes escaped).
std::string quote(const std::string& s) {
  constexpr std::size_t kMax = 40;
  std::string out = "'";
  for (std::size_t i = 0; i < s.size() && i < kMax; ++i) {
    const auto ch = static_cast<unsigned char>(s[i]);
    if (ch < 0x20 || ch >= 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", static_cast<unsigned>(ch));
      out += buf;
    } else {
      out += static_cast<char>(ch);
    }
  }
  if (s.size() > kMax) out += "...";
  return out + "'";
}

std::string describe(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Undefined: return "nothing";
    case YAML::NodeType::Null: return "an empty value";
    case YAML::NodeType::Scalar: return quote(n.Scalar());
    case YAML::NodeType::Sequence: return "a list of " + std::to_string(n.size()) + " items";
    case YAML::NodeType::Map: return "a mapping";
  }
  return "an unknown node";
}

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

}  // namespace

std::string read_text_file(const std::filesystem::path& file) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(file, ec);
  if (ec) throw ConfigError(file.string(), "", 0, "cannot read file: " + ec.message());
  if (size > kMaxYamlBytes) {
    throw ConfigError(file.string(), "", 0,
                      "file is " + std::to_string(size) + " bytes, expected a calibration file of at most " +
                          std::to_string(kMaxYamlBytes) + " bytes");
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) throw ConfigError(file.string(), "", 0, "cannot open file for reading");
  std::string text(static_cast<std::size_t>(size), '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  if (in.bad() || static_cast<std::uintmax_t>(in.gcount()) != size) {
    throw ConfigError(file.string(), "", 0, "read error (file changed while reading?)");
  }
  return text;
}

std::string join_key(const std::string& path, std::string_view key) {
  return path.empty() ? std::string(key) : path + "." + std::string(key);
}

std::string join_index(const std::string& path, std::size_t index) {
  return path + "[" + std::to_string(index) + "]";
}

void YamlReader::fail(const std::string& key_path, const YAML::Node& near, const std::string& message) const {
  throw ConfigError(file_, key_path, line_of(near), message);
}

YAML::Node YamlReader::load(std::string_view text) const {
  if (text.size() > kMaxYamlBytes) {
    throw ConfigError(file_, "", 0,
                      "file is " + std::to_string(text.size()) + " bytes, expected a calibration file of at most " +
                          std::to_string(kMaxYamlBytes) + " bytes");
  }
  YAML::Node root;
  try {
    root = YAML::Load(std::string(text));
  } catch (const YAML::Exception& e) {
    throw ConfigError(file_, "", e.mark.line >= 0 ? e.mark.line + 1 : 0, "YAML syntax error: " + e.msg);
  } catch (const std::exception& e) {
    throw ConfigError(file_, "", 0, std::string("YAML parser failed: ") + e.what());
  }
  if (!root.IsMap()) {
    throw ConfigError(file_, "", line_of(root), "expected a YAML mapping at the top level, got " + describe(root));
  }
  return root;
}

bool YamlReader::is_map(const YAML::Node& n) const { return n.IsDefined() && n.IsMap(); }

YAML::Node YamlReader::child(const YAML::Node& map, const std::string& map_path, std::string_view key,
                             bool required) const {
  if (!is_map(map)) fail(map_path, map, "expected a mapping, got " + describe(map));
  YAML::Node found;
  bool have = false;
  for (const auto& kv : map) {
    if (!kv.first.IsScalar() || kv.first.Scalar() != key) continue;
    if (have) fail(join_key(map_path, key), kv.first, "key appears twice, expected it once");
    found = kv.second;
    have = true;
  }
  if (!have) {
    if (required) fail(join_key(map_path, key), map, "required key is missing");
    return YAML::Node(YAML::NodeType::Undefined);
  }
  return found;
}

double YamlReader::number(const YAML::Node& n, const std::string& path) const {
  if (!n.IsScalar()) fail(path, n, "expected a number, got " + describe(n));
  double v = 0.0;
  try {
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    fail(path, n, "expected a number, got " + describe(n));
  }
  if (!std::isfinite(v)) fail(path, n, "expected a finite number, got " + describe(n));
  return v;
}

std::vector<double> YamlReader::number_list(const YAML::Node& n, const std::string& path,
                                            std::size_t max_count) const {
  if (!n.IsSequence()) fail(path, n, "expected a list of numbers, got " + describe(n));
  if (n.size() > max_count) {
    fail(path, n, "expected at most " + std::to_string(max_count) + " numbers, got " + std::to_string(n.size()));
  }
  std::vector<double> out;
  out.reserve(n.size());
  for (std::size_t i = 0; i < n.size(); ++i) out.push_back(number(n[i], join_index(path, i)));
  return out;
}

std::vector<double> YamlReader::numbers(const YAML::Node& n, const std::string& path, std::size_t count,
                                        std::string_view layout) const {
  const std::string expected = "expected a list of " + std::to_string(count) + " numbers" +
                               (layout.empty() ? std::string() : " " + std::string(layout));
  if (!n.IsSequence()) fail(path, n, expected + ", got " + describe(n));
  if (n.size() != count) fail(path, n, expected + ", got " + std::to_string(n.size()));
  std::vector<double> out;
  out.reserve(count);
  for (std::size_t i = 0; i < count; ++i) out.push_back(number(n[i], join_index(path, i)));
  return out;
}

std::string YamlReader::string(const YAML::Node& n, const std::string& path) const {
  if (!n.IsScalar()) fail(path, n, "expected a text value, got " + describe(n));
  return n.Scalar();
}

Eigen::Matrix4d YamlReader::matrix4_rows(const YAML::Node& n, const std::string& path) const {
  if (!n.IsSequence() || n.size() != 4) {
    fail(path, n, "expected a 4x4 matrix as a list of 4 rows of 4 numbers, got " + describe(n));
  }
  Eigen::Matrix4d T;
  for (std::size_t r = 0; r < 4; ++r) {
    const std::vector<double> row = numbers(n[r], join_index(path, r), 4, "(one matrix row)");
    for (std::size_t c = 0; c < 4; ++c) T(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = row[c];
  }
  return T;
}

Eigen::Matrix4d YamlReader::matrix4_rows_cols_data(const YAML::Node& n, const std::string& path) const {
  if (!is_map(n)) fail(path, n, "expected a matrix mapping {rows: 4, cols: 4, data: [16 numbers]}, got " + describe(n));
  const double rows = number(child(n, path, "rows", true), join_key(path, "rows"));
  const double cols = number(child(n, path, "cols", true), join_key(path, "cols"));
  if (rows != 4.0 || cols != 4.0) {
    fail(path, n, "expected a 4x4 matrix (rows: 4, cols: 4), got rows: " + fmt(rows) + ", cols: " + fmt(cols));
  }
  const std::string data_path = join_key(path, "data");
  const std::vector<double> d = numbers(child(n, path, "data", true), data_path, 16, "(4x4, row-major)");
  Eigen::Matrix4d T;
  for (Eigen::Index r = 0; r < 4; ++r) {
    for (Eigen::Index c = 0; c < 4; ++c) T(r, c) = d[static_cast<std::size_t>(r * 4 + c)];
  }
  return T;
}

Eigen::Isometry3d YamlReader::rigid_transform(const Eigen::Matrix4d& T, const std::string& path,
                                              const YAML::Node& near) const {
  const Eigen::RowVector4d bottom = T.row(3);
  if ((bottom - Eigen::RowVector4d(0.0, 0.0, 0.0, 1.0)).cwiseAbs().maxCoeff() > kBottomRowTolerance) {
    fail(path, near,
         "expected a homogeneous transform with bottom row [0 0 0 1], got [" + fmt(bottom(0)) + " " + fmt(bottom(1)) +
             " " + fmt(bottom(2)) + " " + fmt(bottom(3)) + "]");
  }
  const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
  const double det = R.determinant();
  if (!(det > 0.0)) {
    fail(path, near, "rotation block has determinant " + fmt(det) + " (a reflection or degenerate), expected a rotation");
  }
  const double err = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (!(err <= kOrthonormalTolerance)) {
    fail(path, near,
         "rotation block is not orthonormal: max |R^T R - I| = " + fmt(err) + ", expected at most " +
             fmt(kOrthonormalTolerance));
  }
  // Nearest rotation in the Frobenius norm: R' = U V^T (det > 0 and small error keep det(U V^T) = +1).
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = svd.matrixU() * svd.matrixV().transpose();
  out.translation() = T.topRightCorner<3, 1>();
  return out;
}

void YamlReader::read_pinhole_intrinsics(const YAML::Node& n, const std::string& path,
                                         core::CameraCalibration& c) const {
  const std::vector<double> v = numbers(n, path, 4, "[fu fv pu pv]");
  if (!(v[0] > 0.0) || !(v[1] > 0.0)) {
    fail(path, n, "expected positive focal lengths fu, fv, got fu = " + fmt(v[0]) + ", fv = " + fmt(v[1]));
  }
  c.fx_px = v[0];
  c.fy_px = v[1];
  c.cx_px = v[2];
  c.cy_px = v[3];
}

void YamlReader::read_resolution(const YAML::Node& n, const std::string& path, core::CameraCalibration& c) const {
  const std::vector<double> v = numbers(n, path, 2, "[width height]");
  constexpr double kMaxSide = 65535.0;
  for (const double side : v) {
    if (!(side >= 1.0 && side <= kMaxSide && side == std::floor(side))) {
      fail(path, n, "expected whole pixel counts in [1, 65535], got [" + fmt(v[0]) + " " + fmt(v[1]) + "]");
    }
  }
  c.width_px = static_cast<int>(v[0]);
  c.height_px = static_cast<int>(v[1]);
}

core::CameraModelType YamlReader::distortion_model(const YAML::Node& n, const std::string& path,
                                                   std::string_view accepted) const {
  const std::string name = string(n, path);
  if (name == "radtan" || name == "radial-tangential") return core::CameraModelType::kPinholeRadtan;
  if (name == "equidistant") return core::CameraModelType::kPinholeEquidistant;
  if (name == "none") return core::CameraModelType::kPinhole;
  fail(path, n, "unsupported distortion model " + quote(name) + ", expected one of " + std::string(accepted));
}

void YamlReader::read_distortion_coeffs(const YAML::Node& n, const std::string& path,
                                        core::CameraCalibration& c) const {
  switch (c.model) {
    case core::CameraModelType::kPinholeRadtan: {
      const std::vector<double> v = numbers(n, path, 4, "[k1 k2 p1 p2] for radtan");
      c.distortion = {v[0], v[1], v[2], v[3]};
      return;
    }
    case core::CameraModelType::kPinholeEquidistant: {
      const std::vector<double> v = numbers(n, path, 4, "[k1 k2 k3 k4] for equidistant");
      c.distortion = {v[0], v[1], v[2], v[3]};
      return;
    }
    case core::CameraModelType::kPinhole: {
      if (!n.IsDefined() || n.IsNull()) break;
      const std::vector<double> v = number_list(n, path, 8);
      for (const double k : v) {
        if (k != 0.0) fail(path, n, "expected no (or all-zero) coefficients for distortion model none, got " + fmt(k));
      }
      break;
    }
  }
  c.distortion = {0.0, 0.0, 0.0, 0.0};
}

}  // namespace vio::firmware::detail
