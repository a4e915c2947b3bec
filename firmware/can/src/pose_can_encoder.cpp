#include "vio/firmware/pose_can_encoder.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "vio_can.h"

namespace vio::firmware {
namespace {

constexpr double rad_to_deg = 180.0 / std::numbers::pi;

hal::CanFrame& classic_frame(hal::CanFrame& f, std::uint32_t id) noexcept {
  f = hal::CanFrame{};
  f.id = id;
  f.len = VIO_CAN_CLASSIC_LEN;
  return f;
}

bool due(std::uint16_t divider, std::uint64_t epoch) noexcept {
  return divider != 0 && epoch % divider == 0;
}

}  // namespace

void validate(const PoseCanConfig& config) {
  if (config.base_id > VIO_CAN_BASE_ID_MAX) {
    throw std::invalid_argument("PoseCanConfig.base_id " + std::to_string(config.base_id) +
                                ": base + 0x22 must be an 11-bit identifier, so base <= " +
                                std::to_string(VIO_CAN_BASE_ID_MAX));
  }
  const std::uint16_t state = config.classic_divider[static_cast<std::size_t>(PoseFrame::state)];
  for (std::size_t k = 1; k < pose_frame_count; ++k) {
    const std::uint16_t d = config.classic_divider[k];
    if (d != 0 && (state == 0 || d % state != 0)) {
      throw std::invalid_argument("PoseCanConfig.classic_divider[" + std::to_string(k) + "] = " +
                                  std::to_string(d) + ": must be 0 or a multiple of the State divider (" +
                                  std::to_string(state) + "), or its epochs would carry no time stamp");
    }
  }
}

PoseCanEncoder::PoseCanEncoder(const PoseCanConfig& config) : config_(config) { validate(config_); }

std::size_t PoseCanEncoder::encode(const CanPose& pose,
                                   std::span<hal::CanFrame, max_frames_per_epoch> out) noexcept {
  const std::uint32_t base = config_.base_id;
  const auto& div = config_.classic_divider;
  auto sends = [&](PoseFrame f) { return due(div[static_cast<std::size_t>(f)], epoch_); };
  const bool saturate_time = pose.t_ns < 0;
  const std::uint64_t t_us = saturate_time ? 0U : static_cast<std::uint64_t>(pose.t_ns / 1000);
  const double yaw_sigma_deg = pose.yaw_sigma_rad * rad_to_deg;
  const double tilt_sigma_deg = pose.roll_pitch_sigma_rad * rad_to_deg;

  // The State frame comes first but carries the epoch's Saturated flag, so the other frames are
  // encoded into out[1..] before it.
  std::size_t n = 1;
  unsigned clamped = saturate_time ? 1U : 0U;
  if (sends(PoseFrame::position_x)) {
    const vio_can_position_x m{seq_, pose.p_w_i[0], pose.position_sigma_m, pose.tracked_features};
    clamped |= vio_can_position_x_encode(&m, classic_frame(out[n++], base + VIO_CAN_OFFSET_POSITION_X).data.data());
  }
  if (sends(PoseFrame::position_y)) {
    const vio_can_position_y m{seq_, pose.p_w_i[1], yaw_sigma_deg, pose.inliers};
    clamped |= vio_can_position_y_encode(&m, classic_frame(out[n++], base + VIO_CAN_OFFSET_POSITION_Y).data.data());
  }
  if (sends(PoseFrame::position_z)) {
    const vio_can_position_z m{seq_, pose.p_w_i[2], tilt_sigma_deg};
    clamped |= vio_can_position_z_encode(&m, classic_frame(out[n++], base + VIO_CAN_OFFSET_POSITION_Z).data.data());
  }
  if (sends(PoseFrame::orientation)) {
    const vio_can_orientation m{seq_, pose.q_w_i[0], pose.q_w_i[1], pose.q_w_i[2], pose.q_w_i[3]};
    clamped |= vio_can_orientation_encode(&m, classic_frame(out[n++], base + VIO_CAN_OFFSET_ORIENTATION).data.data());
  }
  if (sends(PoseFrame::velocity)) {
    const vio_can_velocity m{seq_, pose.v_w_mps[0], pose.v_w_mps[1], pose.v_w_mps[2]};
    clamped |= vio_can_velocity_encode(&m, classic_frame(out[n++], base + VIO_CAN_OFFSET_VELOCITY).data.data());
  }
  if (sends(PoseFrame::angular_rate)) {
    const vio_can_angular_rate m{seq_, pose.omega_i_rps[0], pose.omega_i_rps[1], pose.omega_i_rps[2]};
    clamped |= vio_can_angular_rate_encode(&m, classic_frame(out[n++], base + VIO_CAN_OFFSET_ANGULAR_RATE).data.data());
  }
  if (due(config_.fd_divider, epoch_)) {
    vio_can_pose_fd m{};
    m.seq = seq_;
    m.status = static_cast<std::uint8_t>(pose.status);
    m.imu_only = pose.imu_only;
    m.saturated = saturate_time;
    m.reset_counter = pose.reset_counter;
    m.tracked_features = pose.tracked_features;
    m.inliers = pose.inliers;
    m.timestamp_us = t_us;
    for (std::size_t k = 0; k < 3; ++k) {
      m.position_m[k] = pose.p_w_i[k];
      m.vel_mps[k] = pose.v_w_mps[k];
      m.rate_rps[k] = pose.omega_i_rps[k];
    }
    for (std::size_t k = 0; k < 4; ++k) m.q[k] = pose.q_w_i[k];
    m.position_sigma_m = pose.position_sigma_m;
    m.yaw_sigma_deg = yaw_sigma_deg;
    m.roll_pitch_sigma_deg = tilt_sigma_deg;
    hal::CanFrame& f = out[n++];
    f = hal::CanFrame{};
    f.id = base + VIO_CAN_OFFSET_POSE_FD;
    f.fd = true;
    f.brs = true;
    f.len = VIO_CAN_FD_LEN;
    clamped |= vio_can_pose_fd_encode(&m, f.data.data());
  }

  // The State frame goes whenever anything goes (validate() makes the dividers say so); an epoch
  // with only the FD frame (classic dividers 0) shifts the frames down by one.
  if (sends(PoseFrame::state)) {
    const vio_can_state m{seq_, t_us, static_cast<std::uint8_t>(pose.status), pose.imu_only, pose.reset_counter,
                          clamped != 0U};
    clamped |= vio_can_state_encode(&m, classic_frame(out[0], base + VIO_CAN_OFFSET_STATE).data.data());
  } else {
    for (std::size_t k = 1; k < n; ++k) out[k - 1] = out[k];
    --n;
  }
  if (clamped != 0U) ++saturated_epochs_;
  ++seq_;
  ++epoch_;
  return n;
}

double largest_sigma_3x3(const std::array<double, 9>& c) noexcept {
  const double a00 = c[0], a01 = c[1], a02 = c[2], a11 = c[4], a12 = c[5], a22 = c[8];
  for (double v : {a00, a01, a02, a11, a12, a22}) {
    if (!std::isfinite(v)) return std::numeric_limits<double>::quiet_NaN();
  }
  const double off = a01 * a01 + a02 * a02 + a12 * a12;
  double largest = 0.0;
  if (off == 0.0) {
    largest = std::max({a00, a11, a22});
  } else {
    // A = q I + p B with q = tr(A)/3, p = sqrt(tr((A - qI)^2)/6); eigenvalues of B are
    // 2 cos(phi + 2 pi k / 3) with phi = acos(det(B)/2)/3; the largest is k = 0.
    const double q = (a00 + a11 + a22) / 3.0;
    const double d0 = a00 - q, d1 = a11 - q, d2 = a22 - q;
    const double p = std::sqrt((d0 * d0 + d1 * d1 + d2 * d2 + 2.0 * off) / 6.0);
    const double b00 = d0 / p, b11 = d1 / p, b22 = d2 / p, b01 = a01 / p, b02 = a02 / p, b12 = a12 / p;
    const double det = b00 * (b11 * b22 - b12 * b12) - b01 * (b01 * b22 - b12 * b02) + b02 * (b01 * b12 - b11 * b02);
    const double r = std::clamp(det / 2.0, -1.0, 1.0);
    const double phi = std::acos(r) / 3.0;
    largest = q + 2.0 * p * std::cos(phi);
  }
  if (!(largest >= 0.0)) return std::numeric_limits<double>::quiet_NaN();
  return std::sqrt(largest);
}

}  // namespace vio::firmware
