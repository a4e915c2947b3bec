#pragma once
// Wheel odometry of a simulated ground robot, as its drive controller would put it on CAN
// (VIO_WheelSpeed, firmware/can/vio.dbc): the forward speed of the axle point and the yaw rate, from
// the motion spline, with white noise and an optional scale error (worn or mis-sized wheels), written
// as a `candump -l` log on the dataset's clock (seconds = EuRoC nanoseconds / 1e9), which
// `vio-firmware --replay DIR --can-in FILE` delivers when the replay reaches each time.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "vio/tools/sim/se3_spline.hpp"

namespace vio::tools {

struct WheelOdometryConfig {
  double rate_hz = 50.0;              // the DBC's suggested 20 ms cycle is 50 Hz
  double speed_noise_mps = 0.01;      // 1 sigma per frame
  double yaw_rate_noise_rps = 0.002;  // 1 sigma per frame
  double scale = 1.0;                 // reported = scale * true speed (1.05: wheels 5 % too small)
  // The vehicle's axes in the body (IMU) frame and the axle point; the defaults are the profiles'
  // mounting (motion_profile.hpp: body z forward, x up) with the IMU on the axle.
  Eigen::Vector3d forward_i = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d up_i = Eigen::Vector3d::UnitX();
  Eigen::Vector3d p_i_v_m = Eigen::Vector3d::Zero();
  std::uint32_t base_id = 0x300;  // VIO_WheelSpeed is base + 0x22
  std::string interface = "can0";
};

struct WheelOdometrySample {
  std::int64_t t_ns = 0;
  double speed_mps = 0.0;     // forward, of the axle point
  double yaw_rate_rps = 0.0;  // about up, counter-clockwise seen from above
};

// Samples at rate_hz over [t_begin_ns, t_end_ns] (inside the spline). Throws std::invalid_argument
// on a rate <= 0, negative noise, a non-finite scale or axes that are not orthogonal unit vectors.
std::vector<WheelOdometrySample> synthesize_wheel_odometry(const Se3Spline& spline, std::int64_t t_begin_ns,
                                                           std::int64_t t_end_ns, const WheelOdometryConfig& config,
                                                           std::uint64_t seed);

// One VIO_WheelSpeed frame per sample (DLC 8, the counter +1 per frame). Throws std::runtime_error
// naming the file when it cannot be written.
void write_wheel_speed_candump(const std::filesystem::path& file, const std::vector<WheelOdometrySample>& samples,
                               const WheelOdometryConfig& config);

}  // namespace vio::tools
