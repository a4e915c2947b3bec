#pragma once
// Roll and pitch (the part of R_w_i that gravity observes) in the Z-Y-X Tait-Bryan convention
// R_w_i = Rz(yaw) Ry(pitch) Rx(roll). Both depend only on the body-frame up direction
// u = R_w_i^T e_z (the last row of R_w_i), so they are unchanged by any yaw applied in w.
#include <Eigen/Core>

namespace vio::core {

struct RollPitch {
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
};

RollPitch roll_pitch_of(const Eigen::Matrix3d& R_w_i);

// The rotation with yaw = 0 whose up direction in the body frame is up_i (any non-zero vector, e.g.
// the mean specific force at rest, which points along +z_w: f = R_w_i^T (0 - g_w)).
// roll = atan2(u_y, u_z), pitch = atan2(-u_x, sqrt(u_y^2 + u_z^2)).
Eigen::Matrix3d rotation_from_up_direction(const Eigen::Vector3d& up_i);

// Angle between the up directions of two orientations (yaw-free tilt error), rad.
double tilt_angle_between(const Eigen::Matrix3d& R_w_a, const Eigen::Matrix3d& R_w_b);

}  // namespace vio::core
