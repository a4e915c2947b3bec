#pragma once
// Test support for the vio_core_imu tests: the shared reference data folder and minimal readers of
// the EuRoC/ASL IMU csv and state_groundtruth_estimate0 csv (the trajectory readers of
// vio_core_trajectory drop v and the biases, which these tests need).
#include <charconv>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "vio/core/imu/imu_bias.hpp"
#include "vio/core/imu/imu_measurement.hpp"
#include "vio/core/imu/nav_state.hpp"

namespace vio::core::imu_test {

#ifndef VIO_SHARED_DATA_DIR
#error "VIO_SHARED_DATA_DIR must be defined by the build"
#endif

inline std::filesystem::path shared_data_dir() { return VIO_SHARED_DATA_DIR; }

// Splits a comma-separated line into doubles (first column as int64 ns). Throws naming file/line.
inline std::vector<double> parse_row(const std::string& line, const std::string& file,
                                     std::size_t line_no, std::size_t expected_fields,
                                     int64_t& t_ns) {
  std::vector<double> values;
  std::size_t pos = 0;
  std::size_t field = 0;
  while (pos <= line.size()) {
    std::size_t end = line.find(',', pos);
    if (end == std::string::npos) end = line.size();
    std::string_view tok(line.data() + pos, end - pos);
    while (!tok.empty() && (tok.front() == ' ' || tok.front() == '\t')) tok.remove_prefix(1);
    while (!tok.empty() && (tok.back() == ' ' || tok.back() == '\r' || tok.back() == '\t')) {
      tok.remove_suffix(1);
    }
    if (field == 0) {
      const auto res = std::from_chars(tok.data(), tok.data() + tok.size(), t_ns);
      if (res.ec != std::errc{} || res.ptr != tok.data() + tok.size()) {
        throw std::runtime_error(file + ": line " + std::to_string(line_no) +
                                 ": expected an integer ns timestamp in column 1");
      }
    } else {
      double v = 0.0;
      const auto res = std::from_chars(tok.data(), tok.data() + tok.size(), v);
      if (res.ec != std::errc{} || res.ptr != tok.data() + tok.size()) {
        throw std::runtime_error(file + ": line " + std::to_string(line_no) +
                                 ": expected a number in column " + std::to_string(field + 1));
      }
      values.push_back(v);
    }
    ++field;
    pos = end + 1;
  }
  if (field != expected_fields) {
    throw std::runtime_error(file + ": line " + std::to_string(line_no) + ": expected " +
                             std::to_string(expected_fields) + " fields, got " +
                             std::to_string(field));
  }
  return values;
}

template <typename F>
void for_each_data_line(const std::filesystem::path& path, std::size_t fields, F&& f) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path.string() + ": cannot open");
  std::string line;
  std::size_t line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line[0] == '#' || line == "\r") continue;
    int64_t t_ns = 0;
    const std::vector<double> v = parse_row(line, path.string(), line_no, fields, t_ns);
    f(t_ns, v);
  }
}

// imu0/data.csv: t_ns, w_xyz [rad/s], a_xyz [m/s^2].
inline std::vector<ImuMeasurement> read_euroc_imu(const std::filesystem::path& path) {
  std::vector<ImuMeasurement> out;
  for_each_data_line(path, 7, [&](int64_t t_ns, const std::vector<double>& v) {
    ImuMeasurement m;
    m.t_ns = t_ns;
    m.gyro_rps = {v[0], v[1], v[2]};
    m.accel_mps2 = {v[3], v[4], v[5]};
    out.push_back(m);
  });
  return out;
}

struct GroundTruthState {
  NavState state;  // R_w_i from q_w_i (w x y z in the file)
  ImuBias bias;
};

// state_groundtruth_estimate0 layout: t_ns, p_xyz, q_wxyz, v_xyz, bg_xyz, ba_xyz.
inline std::vector<GroundTruthState> read_euroc_ground_truth(const std::filesystem::path& path) {
  std::vector<GroundTruthState> out;
  for_each_data_line(path, 17, [&](int64_t t_ns, const std::vector<double>& v) {
    GroundTruthState g;
    g.state.t_ns = t_ns;
    g.state.p_w = {v[0], v[1], v[2]};
    g.state.R_w_i = Eigen::Quaterniond(v[3], v[4], v[5], v[6]).normalized().toRotationMatrix();
    g.state.v_w = {v[7], v[8], v[9]};
    g.bias.gyro_rps = {v[10], v[11], v[12]};
    g.bias.accel_mps2 = {v[13], v[14], v[15]};
    out.push_back(g);
  });
  return out;
}

}  // namespace vio::core::imu_test
