#pragma once
// Plain rows of the EuRoC/ASL `mav0/<sensor>/data.csv` files (Burri et al., "The EuRoC micro aerial
// vehicle datasets", IJRR 2016). Timestamps are int64 ns as written in the files (EuRoC camera stamps
// are mid-exposure already). SI units.
#include <array>
#include <cstdint>
#include <string>

namespace vio::drivers {

// imu0/data.csv: `#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y,w_RS_S_z,a_RS_S_x [m s^-2],a_RS_S_y,a_RS_S_z`
// (angular rate and specific force of sensor S, expressed in S).
struct EurocImuRow {
  int64_t t_ns = 0;
  std::array<double, 3> gyro_rps{};
  std::array<double, 3> accel_mps2{};
};

// camN/data.csv: `#timestamp [ns],filename`; the file lives in camN/data/.
struct EurocImageRow {
  int64_t t_ns = 0;
  std::string filename;
};

// state_groundtruth_estimate0/data.csv (17 columns): t, p_RS_R (m), q_RS (w x y z in the file),
// v_RS_R (m/s), b_w_RS_S (rad/s), b_a_RS_S (m/s^2). R is the world frame w, S the body frame i, so
// p/q are T_w_i. In memory the quaternion is kept x y z w (the project's order); the reader and
// writer convert from/to EuRoC's w-first column order.
struct EurocGroundTruthRow {
  int64_t t_ns = 0;
  std::array<double, 3> p_w_i_m{};
  std::array<double, 4> q_w_i_xyzw{0.0, 0.0, 0.0, 1.0};
  std::array<double, 3> v_w_i_mps{};
  std::array<double, 3> gyro_bias_rps{};
  std::array<double, 3> accel_bias_mps2{};
};

}  // namespace vio::drivers
