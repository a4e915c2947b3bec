#pragma once
// PoseCanEncoder: one estimator pose (an "epoch") -> the CAN frames of the VIO pose protocol
// (firmware/can/vio.dbc, layout and rationale in firmware/can/README.md). The bytes come from
// vio_can.h, the same C99 codec the MCU consumers compile, so there is one codec.
//
// Real-time: encode() allocates nothing, locks nothing and does no I/O.
#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>

#include "vio/hal/can_bus.hpp"

namespace vio::firmware {

// Same values as VIO_State.Status in the DBC.
enum class VioStatus : std::uint8_t { initialising = 0, tracking = 1, inertial_only = 2, lost = 3 };

// A pose as the estimator publishes it. SI units; frames as in the developers' guide.
struct CanPose {
  std::int64_t t_ns = 0;                          // sensor time of the pose, CLOCK_MONOTONIC
  std::array<double, 3> p_w_i{};                  // m, world
  std::array<double, 4> q_w_i{0.0, 0.0, 0.0, 1.0};  // x y z w, Hamilton, body to world
  std::array<double, 3> v_w_mps{};                // m/s, world
  std::array<double, 3> omega_i_rps{};            // rad/s, body, bias-corrected
  // 1-sigma uncertainties; NaN = unknown (sent as the invalid pattern). position_sigma_m is the
  // square root of the largest eigenvalue of the 3x3 position covariance (largest_sigma_3x3()).
  double position_sigma_m = std::numeric_limits<double>::quiet_NaN();
  double yaw_sigma_rad = std::numeric_limits<double>::quiet_NaN();
  double roll_pitch_sigma_rad = std::numeric_limits<double>::quiet_NaN();
  VioStatus status = VioStatus::initialising;
  bool imu_only = false;            // propagated by the IMU only, no camera update this epoch
  std::uint8_t reset_counter = 0;   // +1 (wrapping) per estimator re-initialisation
  std::uint32_t tracked_features = 0;
  std::uint32_t inliers = 0;
};

// Index of each classic frame in PoseCanConfig::classic_divider (= its identifier offset).
enum class PoseFrame : std::uint8_t {
  state = 0, position_x, position_y, position_z, orientation, velocity, angular_rate
};
inline constexpr std::size_t pose_frame_count = 7;

struct PoseCanConfig {
  std::uint32_t base_id = 0x300;  // 11-bit; base + 0x22 must still fit in 11 bits
  // A classic frame goes out in epoch e when divider != 0 and e % divider == 0. Default: the pose
  // group (State, Position X/Y/Z, Orientation) every epoch (200 Hz), Velocity and AngularRate
  // every 4th (50 Hz). The State divider must divide every other non-zero divider, so that an
  // epoch that sends anything also sends its State (the time stamp).
  std::array<std::uint16_t, pose_frame_count> classic_divider{1, 1, 1, 1, 1, 4, 4};
  std::uint16_t fd_divider = 0;  // VIO_PoseFD (64-byte CAN FD, BRS); 0 = never
};

// Throws std::invalid_argument saying which field is wrong.
void validate(const PoseCanConfig& config);

class PoseCanEncoder {
 public:
  static constexpr std::size_t max_frames_per_epoch = pose_frame_count + 1;

  explicit PoseCanEncoder(const PoseCanConfig& config);  // validates (throws std::invalid_argument)

  // Encodes the next epoch into out[0..n), n returned; State first, then by identifier, the FD
  // frame last. Every frame of the epoch carries the same Seq; Seq then advances (mod 256).
  std::size_t encode(const CanPose& pose, std::span<hal::CanFrame, max_frames_per_epoch> out) noexcept;

  [[nodiscard]] std::uint8_t next_seq() const noexcept { return seq_; }
  [[nodiscard]] std::uint64_t epochs() const noexcept { return epoch_; }
  // Epochs in which at least one signal was clamped (and State.Saturated was set).
  [[nodiscard]] std::uint64_t saturated_epochs() const noexcept { return saturated_epochs_; }
  [[nodiscard]] const PoseCanConfig& config() const noexcept { return config_; }

 private:
  PoseCanConfig config_;
  std::uint8_t seq_ = 0;
  std::uint64_t epoch_ = 0;
  std::uint64_t saturated_epochs_ = 0;
};

// Square root of the largest eigenvalue of a symmetric 3x3 matrix (row-major; only the upper
// triangle is read), by the closed-form trigonometric solution of the characteristic cubic
// (O. K. Smith, "Eigenvalues of a symmetric 3x3 matrix", CACM 4(4), 1961). NaN for a non-finite
// input or a negative largest eigenvalue (not a covariance).
[[nodiscard]] double largest_sigma_3x3(const std::array<double, 9>& cov) noexcept;

}  // namespace vio::firmware
