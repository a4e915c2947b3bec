/* vio_can.h: codec of the VIO pose protocol on CAN (firmware/can/vio.dbc is the same layout for
 * standard tools; firmware/can/README.md explains every choice).
 *
 * Dependency-free C99 (stdint.h, stdbool.h, math.h only), also valid C++, for MCU consumers: copy
 * this one file. Everything is `static inline`, nothing allocates, nothing keeps state.
 *
 * Per message: a struct in physical units (the DBC's units: m, m/s, rad/s, deg, us),
 *   unsigned vio_can_<msg>_encode(const struct vio_can_<msg> *in, uint8_t data[8]);
 *   void     vio_can_<msg>_decode(const uint8_t data[8], struct vio_can_<msg> *out);
 * and the raw layout as VIO_CAN_<MSG>_<SIGNAL>_START / _LEN constants for integer-only consumers
 * (vio_can_get_u / vio_can_get_s below read any Intel-order signal; raw * factor = physical).
 *
 * Conventions (all signals little-endian "Intel" order, start bit = LSB, DBC bit numbering:
 * bit b is bit (b % 8) of byte b / 8):
 *  - Saturation: a value beyond a signal's range is clamped to the nearest valid raw value and the
 *    encoder's return value has bit k set, k = index of the signal in the message (Seq = bit 0, then
 *    in the order of the struct). The firmware ORs these per epoch into State.Saturated.
 *  - Invalid: NaN encodes as the signal's "invalid" raw pattern: the minimum raw value for signed
 *    signals (e.g. int32 0x80000000), all ones for unsigned ones (e.g. 0xFFFF). The valid range is
 *    symmetric (-max..max) resp. 0..all-ones - 1. Decoding an invalid pattern gives NaN. A negative
 *    sigma is no sigma and encodes as invalid too.
 *  - Rounding: to nearest, halves away from zero (C99 round()).
 */
#ifndef VIO_CAN_H
#define VIO_CAN_H

#include <math.h>
#include <stdbool.h>
#include <stdint.h>

#ifdef __cplusplus
#define VIO_CAN_CAST(T, x) (static_cast<T>(x))
#else
#define VIO_CAN_CAST(T, x) ((T)(x))
#endif

/* ---- identifiers: 11-bit, base + offset; the base is configurable (default 0x300) ---------- */
#define VIO_CAN_BASE_ID_DEFAULT 0x300u
#define VIO_CAN_OFFSET_STATE 0x00u
#define VIO_CAN_OFFSET_POSITION_X 0x01u
#define VIO_CAN_OFFSET_POSITION_Y 0x02u
#define VIO_CAN_OFFSET_POSITION_Z 0x03u
#define VIO_CAN_OFFSET_ORIENTATION 0x04u
#define VIO_CAN_OFFSET_VELOCITY 0x05u
#define VIO_CAN_OFFSET_ANGULAR_RATE 0x06u
#define VIO_CAN_OFFSET_POSE_FD 0x10u
#define VIO_CAN_OFFSET_COMMAND 0x20u
#define VIO_CAN_OFFSET_COMMAND_ACK 0x21u
#define VIO_CAN_OFFSET_WHEEL_SPEED 0x22u
/* Largest base such that base + 0x22 is still an 11-bit identifier. */
#define VIO_CAN_BASE_ID_MAX (0x7FFu - VIO_CAN_OFFSET_WHEEL_SPEED)

#define VIO_CAN_CLASSIC_LEN 8u /* every classic frame we send has DLC 8 */
#define VIO_CAN_FD_LEN 64u
/* Shortest payload a receiver accepts for the inbound frames (the senders may use DLC < 8). */
#define VIO_CAN_COMMAND_MIN_LEN 2u
#define VIO_CAN_WHEEL_SPEED_MIN_LEN 5u

/* ---- bit helpers: Intel-order signals of any start bit and length 1..64 ---------------------- */

/* Unsigned value of the `len`-bit signal starting at bit `start` (LSB first). */
static inline uint64_t vio_can_get_u(const uint8_t *data, unsigned start, unsigned len) {
  uint64_t v = 0;
  unsigned i;
  for (i = 0; i < len; ++i) {
    const unsigned bit = start + i;
    if ((data[bit >> 3] >> (bit & 7u)) & 1u) {
      v |= VIO_CAN_CAST(uint64_t, 1) << i;
    }
  }
  return v;
}

/* Writes the low `len` bits of v at bit `start`, leaving the other bits of data untouched. */
static inline void vio_can_set_u(uint8_t *data, unsigned start, unsigned len, uint64_t v) {
  unsigned i;
  for (i = 0; i < len; ++i) {
    const unsigned bit = start + i;
    const uint8_t mask = VIO_CAN_CAST(uint8_t, 1u << (bit & 7u));
    if ((v >> i) & 1u) {
      data[bit >> 3] = VIO_CAN_CAST(uint8_t, data[bit >> 3] | mask);
    } else {
      data[bit >> 3] = VIO_CAN_CAST(uint8_t, data[bit >> 3] & VIO_CAN_CAST(uint8_t, ~mask));
    }
  }
}

/* Two's complement `len`-bit signal (len 2..63), sign-extended. */
static inline int64_t vio_can_get_s(const uint8_t *data, unsigned start, unsigned len) {
  const uint64_t u = vio_can_get_u(data, start, len);
  const uint64_t sign = VIO_CAN_CAST(uint64_t, 1) << (len - 1u);
  /* (u ^ sign) - sign maps 0..2^len-1 onto -2^(len-1)..2^(len-1)-1 without an implementation-
   * defined unsigned-to-signed conversion. */
  return VIO_CAN_CAST(int64_t, u ^ sign) - VIO_CAN_CAST(int64_t, sign);
}

static inline void vio_can_set_s(uint8_t *data, unsigned start, unsigned len, int64_t v) {
  vio_can_set_u(data, start, len, VIO_CAN_CAST(uint64_t, v)); /* modulo 2^64, then low len bits */
}

/* ---- scaling: physical = raw / scale (scale = 1 / DBC factor) -------------------------------- */

static inline int64_t vio_can_signed_max(unsigned len) {
  return (VIO_CAN_CAST(int64_t, 1) << (len - 1u)) - 1;
}
static inline int64_t vio_can_signed_invalid(unsigned len) { return -vio_can_signed_max(len) - 1; }
static inline uint64_t vio_can_unsigned_invalid(unsigned len) {
  return len >= 64u ? UINT64_MAX : (VIO_CAN_CAST(uint64_t, 1) << len) - 1u;
}

/* Physical -> signed raw: NaN -> invalid (minimum); beyond +-max -> +-max and *clamped = true. */
static inline int64_t vio_can_quantize_s(double v, double scale, unsigned len, bool *clamped) {
  const int64_t max = vio_can_signed_max(len);
  double r;
  if (isnan(v)) {
    return -max - 1;
  }
  r = round(v * scale);
  if (r > VIO_CAN_CAST(double, max)) {
    *clamped = true;
    return max;
  }
  if (r < -VIO_CAN_CAST(double, max)) {
    *clamped = true;
    return -max;
  }
  return VIO_CAN_CAST(int64_t, r);
}

/* Physical -> unsigned raw (len <= 32): NaN or negative -> invalid (all ones); beyond max -> the
 * largest valid value (all ones - 1) and *clamped = true. */
static inline uint64_t vio_can_quantize_u(double v, double scale, unsigned len, bool *clamped) {
  const uint64_t invalid = vio_can_unsigned_invalid(len);
  double r;
  if (isnan(v) || v < 0.0) {
    return invalid;
  }
  r = round(v * scale);
  if (r > VIO_CAN_CAST(double, invalid - 1u)) {
    *clamped = true;
    return invalid - 1u;
  }
  return VIO_CAN_CAST(uint64_t, r);
}

static inline double vio_can_dequantize_s(int64_t raw, double scale, unsigned len) {
  if (raw == vio_can_signed_invalid(len)) {
    return VIO_CAN_CAST(double, NAN);
  }
  return VIO_CAN_CAST(double, raw) / scale;
}

static inline double vio_can_dequantize_u(uint64_t raw, double scale, unsigned len) {
  if (raw == vio_can_unsigned_invalid(len)) {
    return VIO_CAN_CAST(double, NAN);
  }
  return VIO_CAN_CAST(double, raw) / scale;
}

/* A count that saturates at 255 ("255 or more"). */
static inline uint8_t vio_can_count_u8(unsigned v, bool *clamped) {
  if (v > 255u) {
    *clamped = true;
    return 255u;
  }
  return VIO_CAN_CAST(uint8_t, v);
}

static inline void vio_can_zero(uint8_t *data, unsigned n) {
  unsigned i;
  for (i = 0; i < n; ++i) {
    data[i] = 0u;
  }
}

/* Scales (1 / DBC factor) of the signal families. */
#define VIO_CAN_SCALE_MM 1000.0          /* 0.001 m, 0.001 m/s, 0.001 rad/s */
#define VIO_CAN_SCALE_CENTIDEG 100.0     /* 0.01 deg */
#define VIO_CAN_SCALE_QUAT14 8191.0      /* classic quaternion component, 14 bit */
#define VIO_CAN_SCALE_QUAT16 32767.0     /* FD quaternion component, 16 bit */
#define VIO_CAN_SCALE_YAW_RATE 10000.0   /* 0.0001 rad/s (wheel odometry) */

/* Every frame of one pose epoch carries the same 8-bit rolling sequence counter in bits 0..7. */
#define VIO_CAN_SEQ_START 0u
#define VIO_CAN_SEQ_LEN 8u

/* ---- base+0x00 VIO_State ---------------------------------------------------------------------- */
enum vio_can_status {
  VIO_CAN_STATUS_INITIALISING = 0,
  VIO_CAN_STATUS_TRACKING = 1,
  VIO_CAN_STATUS_INERTIAL_ONLY = 2,
  VIO_CAN_STATUS_LOST = 3
};
#define VIO_CAN_STATE_TIMESTAMP_START 8u
#define VIO_CAN_STATE_TIMESTAMP_LEN 40u /* wraps every 2^40 us = 12.7 days: receivers unwrap */
#define VIO_CAN_STATE_STATUS_START 48u
#define VIO_CAN_STATE_STATUS_LEN 3u
#define VIO_CAN_STATE_IMU_ONLY_START 51u
#define VIO_CAN_STATE_RESET_COUNTER_START 52u
#define VIO_CAN_STATE_SATURATED_START 60u /* bits 61..63 reserved, sent as 0 */

struct vio_can_state {
  uint8_t seq;
  uint64_t timestamp_us; /* sensor time of the pose, CLOCK_MONOTONIC; encoded modulo 2^40 */
  uint8_t status;        /* enum vio_can_status; 4..7 reserved */
  bool imu_only;         /* the pose is IMU propagation only (no camera update this epoch) */
  uint8_t reset_counter; /* +1 (wrapping) at every estimator (re-)initialisation */
  bool saturated;        /* some signal of this epoch was clamped to its range */
};

/* Bit 2 of the result: status > 7 was sent as 3 (lost). The timestamp wraps, it does not clamp. */
static inline unsigned vio_can_state_encode(const struct vio_can_state *in, uint8_t data[8]) {
  unsigned flags = 0u;
  uint8_t status = in->status;
  if (status > 7u) {
    status = VIO_CAN_STATUS_LOST;
    flags |= 1u << 2;
  }
  vio_can_zero(data, 8u);
  vio_can_set_u(data, VIO_CAN_SEQ_START, VIO_CAN_SEQ_LEN, in->seq);
  vio_can_set_u(data, VIO_CAN_STATE_TIMESTAMP_START, VIO_CAN_STATE_TIMESTAMP_LEN, in->timestamp_us);
  vio_can_set_u(data, VIO_CAN_STATE_STATUS_START, VIO_CAN_STATE_STATUS_LEN, status);
  vio_can_set_u(data, VIO_CAN_STATE_IMU_ONLY_START, 1u, in->imu_only ? 1u : 0u);
  vio_can_set_u(data, VIO_CAN_STATE_RESET_COUNTER_START, 8u, in->reset_counter);
  vio_can_set_u(data, VIO_CAN_STATE_SATURATED_START, 1u, in->saturated ? 1u : 0u);
  return flags;
}

static inline void vio_can_state_decode(const uint8_t data[8], struct vio_can_state *out) {
  out->seq = VIO_CAN_CAST(uint8_t, vio_can_get_u(data, VIO_CAN_SEQ_START, VIO_CAN_SEQ_LEN));
  out->timestamp_us = vio_can_get_u(data, VIO_CAN_STATE_TIMESTAMP_START, VIO_CAN_STATE_TIMESTAMP_LEN);
  out->status = VIO_CAN_CAST(uint8_t, vio_can_get_u(data, VIO_CAN_STATE_STATUS_START, VIO_CAN_STATE_STATUS_LEN));
  out->imu_only = vio_can_get_u(data, VIO_CAN_STATE_IMU_ONLY_START, 1u) != 0u;
  out->reset_counter = VIO_CAN_CAST(uint8_t, vio_can_get_u(data, VIO_CAN_STATE_RESET_COUNTER_START, 8u));
  out->saturated = vio_can_get_u(data, VIO_CAN_STATE_SATURATED_START, 1u) != 0u;
}

/* Unwraps a 40-bit timestamp against the previous full value (the first frame's raw value is
 * taken as it is): the step is taken modulo 2^40 and read as a signed 40-bit difference, so any
 * step of less than 6.4 days either way is recovered. */
static inline uint64_t vio_can_unwrap_timestamp_us(uint64_t prev_us, uint64_t raw40) {
  const uint64_t m = (VIO_CAN_CAST(uint64_t, 1) << VIO_CAN_STATE_TIMESTAMP_LEN) - 1u;
  const uint64_t half = VIO_CAN_CAST(uint64_t, 1) << (VIO_CAN_STATE_TIMESTAMP_LEN - 1u);
  const uint64_t step = (raw40 - prev_us) & m;
  if (step < half) {
    return prev_us + step;
  }
  return prev_us - ((m + 1u) - step);
}

/* ---- base+0x01..0x03 VIO_PositionX / Y / Z ---------------------------------------------------- */
#define VIO_CAN_POSITION_START 8u /* PositionX/Y/Z: int32, 0.001 m, world frame */
#define VIO_CAN_POSITION_LEN 32u
#define VIO_CAN_POSITION_SIGMA_START 40u /* X: PositionSigma 0.001 m; Y: YawSigma 0.01 deg; */
#define VIO_CAN_POSITION_SIGMA_LEN 16u   /* Z: RollPitchSigma 0.01 deg (all 1-sigma) */
#define VIO_CAN_POSITION_COUNT_START 56u /* X: TrackedFeatures; Y: Inliers; Z: reserved */

struct vio_can_position_x {
  uint8_t seq;
  double position_x_m;
  double position_sigma_m; /* sqrt of the largest eigenvalue of the 3x3 position covariance */
  unsigned tracked_features;
};
struct vio_can_position_y {
  uint8_t seq;
  double position_y_m;
  double yaw_sigma_deg;
  unsigned inliers;
};
struct vio_can_position_z {
  uint8_t seq;
  double position_z_m;
  double roll_pitch_sigma_deg;
};

/* Shared by the three position frames: Seq, position, sigma (scale), count (count_len 0: none). */
static inline unsigned vio_can_position_encode_(uint8_t seq, double p_m, double sigma, double sigma_scale,
                                                unsigned count, bool has_count, uint8_t data[8]) {
  bool c1 = false;
  bool c2 = false;
  bool c3 = false;
  vio_can_zero(data, 8u);
  vio_can_set_u(data, VIO_CAN_SEQ_START, VIO_CAN_SEQ_LEN, seq);
  vio_can_set_s(data, VIO_CAN_POSITION_START, VIO_CAN_POSITION_LEN,
                vio_can_quantize_s(p_m, VIO_CAN_SCALE_MM, VIO_CAN_POSITION_LEN, &c1));
  vio_can_set_u(data, VIO_CAN_POSITION_SIGMA_START, VIO_CAN_POSITION_SIGMA_LEN,
                vio_can_quantize_u(sigma, sigma_scale, VIO_CAN_POSITION_SIGMA_LEN, &c2));
  if (has_count) {
    vio_can_set_u(data, VIO_CAN_POSITION_COUNT_START, 8u, vio_can_count_u8(count, &c3));
  }
  return (c1 ? 1u << 1 : 0u) | (c2 ? 1u << 2 : 0u) | (c3 ? 1u << 3 : 0u);
}

static inline unsigned vio_can_position_x_encode(const struct vio_can_position_x *in, uint8_t data[8]) {
  return vio_can_position_encode_(in->seq, in->position_x_m, in->position_sigma_m, VIO_CAN_SCALE_MM,
                                  in->tracked_features, true, data);
}
static inline unsigned vio_can_position_y_encode(const struct vio_can_position_y *in, uint8_t data[8]) {
  return vio_can_position_encode_(in->seq, in->position_y_m, in->yaw_sigma_deg, VIO_CAN_SCALE_CENTIDEG,
                                  in->inliers, true, data);
}
static inline unsigned vio_can_position_z_encode(const struct vio_can_position_z *in, uint8_t data[8]) {
  return vio_can_position_encode_(in->seq, in->position_z_m, in->roll_pitch_sigma_deg,
                                  VIO_CAN_SCALE_CENTIDEG, 0u, false, data);
}

static inline double vio_can_position_get_(const uint8_t data[8]) {
  return vio_can_dequantize_s(vio_can_get_s(data, VIO_CAN_POSITION_START, VIO_CAN_POSITION_LEN),
                              VIO_CAN_SCALE_MM, VIO_CAN_POSITION_LEN);
}
static inline double vio_can_position_sigma_get_(const uint8_t data[8], double scale) {
  return vio_can_dequantize_u(vio_can_get_u(data, VIO_CAN_POSITION_SIGMA_START, VIO_CAN_POSITION_SIGMA_LEN),
                              scale, VIO_CAN_POSITION_SIGMA_LEN);
}

static inline void vio_can_position_x_decode(const uint8_t data[8], struct vio_can_position_x *out) {
  out->seq = VIO_CAN_CAST(uint8_t, vio_can_get_u(data, VIO_CAN_SEQ_START, VIO_CAN_SEQ_LEN));
  out->position_x_m = vio_can_position_get_(data);
  out->position_sigma_m = vio_can_position_sigma_get_(data, VIO_CAN_SCALE_MM);
  out->tracked_features = VIO_CAN_CAST(unsigned, vio_can_get_u(data, VIO_CAN_POSITION_COUNT_START, 8u));
}
static inline void vio_can_position_y_decode(const uint8_t data[8], struct vio_can_position_y *out) {
  out->seq = VIO_CAN_CAST(uint8_t, vio_can_get_u(data, VIO_CAN_SEQ_START, VIO_CAN_SEQ_LEN));
  out->position_y_m = vio_can_position_get_(data);
  out->yaw_sigma_deg = vio_can_position_sigma_get_(data, VIO_CAN_SCALE_CENTIDEG);
  out->inliers = VIO_CAN_CAST(unsigned, vio_can_get_u(data, VIO_CAN_POSITION_COUNT_START, 8u));
}
static inline void vio_can_position_z_decode(const uint8_t data[8], struct vio_can_position_z *out) {
  out->seq = VIO_CAN_CAST(uint8_t, vio_can_get_u(data, VIO_CAN_SEQ_START, VIO_CAN_SEQ_LEN));
  out->position_z_m = vio_can_position_get_(data);
  out->roll_pitch_sigma_deg = vio_can_position_sigma_get_(data, VIO_CAN_SCALE_CENTIDEG);
}

/* ---- base+0x04 VIO_Orientation: q_w_i (body to world), Hamilton, 4 x 14 bit ------------------ */
/* All four components are sent (not x, y, z with w rebuilt from the unit norm): rebuilding w is
 * ill-conditioned near w = 0 (a 180 degree turn, e.g. a ground robot driving back) where 16-bit
 * x, y, z give up to 0.8 deg of error; 4 x 14 bit bounds it by 0.014 deg everywhere (README). */
#define VIO_CAN_QUAT_X_START 8u
#define VIO_CAN_QUAT_Y_START 22u
#define VIO_CAN_QUAT_Z_START 36u
#define VIO_CAN_QUAT_W_START 50u
#define VIO_CAN_QUAT_LEN 14u

struct vio_can_orientation {
  uint8_t seq;
  double qx, qy, qz, qw; /* decode: the quantised components (normalise before use) */
};

/* Writes q/|q| with the sign chosen so that w >= 0 (q and -q are the same rotation). A NaN
 * component or |q| < 1e-6 sends all four components as invalid. Never saturates: |q_i| <= 1. */
static inline void vio_can_quat_put_(uint8_t *data, const unsigned start[4], unsigned len, double scale,
                                     double qx, double qy, double qz, double qw) {
  const double n = sqrt(qx * qx + qy * qy + qz * qz + qw * qw);
  double q[4];
  bool clamped = false;
  unsigned k;
  if (isnan(n) || !(n >= 1e-6) || isinf(n)) {
    for (k = 0; k < 4u; ++k) {
      vio_can_set_s(data, start[k], len, vio_can_signed_invalid(len));
    }
    return;
  }
  {
    const double s = (qw < 0.0 ? -1.0 : 1.0) / n;
    q[0] = qx * s;
    q[1] = qy * s;
    q[2] = qz * s;
    q[3] = qw * s;
  }
  for (k = 0; k < 4u; ++k) {
    vio_can_set_s(data, start[k], len, vio_can_quantize_s(q[k], scale, len, &clamped));
  }
}

static inline unsigned vio_can_orientation_encode(const struct vio_can_orientation *in, uint8_t data[8]) {
  static const unsigned start[4] = {VIO_CAN_QUAT_X_START, VIO_CAN_QUAT_Y_START, VIO_CAN_QUAT_Z_START,
                                    VIO_CAN_QUAT_W_START};
  vio_can_zero(data, 8u);
  vio_can_set_u(data, VIO_CAN_SEQ_START, VIO_CAN_SEQ_LEN, in->seq);
  vio_can_quat_put_(data, start, VIO_CAN_QUAT_LEN, VIO_CAN_SCALE_QUAT14, in->qx, in->qy, in->qz, in->qw);
  return 0u;
}

static inline void vio_can_orientation_decode(const uint8_t data[8], struct vio_can_orientation *out) {
  out->seq = VIO_CAN_CAST(uint8_t, vio_can_get_u(data, VIO_CAN_SEQ_START, VIO_CAN_SEQ_LEN));
  out->qx = vio_can_dequantize_s(vio_can_get_s(data, VIO_CAN_QUAT_X_START, VIO_CAN_QUAT_LEN), VIO_CAN_SCALE_QUAT14, VIO_CAN_QUAT_LEN);
  out->qy = vio_can_dequantize_s(vio_can_get_s(data, VIO_CAN_QUAT_Y_START, VIO_CAN_QUAT_LEN), VIO_CAN_SCALE_QUAT14, VIO_CAN_QUAT_LEN);
  out->qz = vio_can_dequantize_s(vio_can_get_s(data, VIO_CAN_QUAT_Z_START, VIO_CAN_QUAT_LEN), VIO_CAN_SCALE_QUAT14, VIO_CAN_QUAT_LEN);
  out->qw = vio_can_dequantize_s(vio_can_get_s(data, VIO_CAN_QUAT_W_START, VIO_CAN_QUAT_LEN), VIO_CAN_SCALE_QUAT14, VIO_CAN_QUAT_LEN);
}

/* ---- base+0x05 VIO_Velocity (v_w, m/s) and base+0x06 VIO_AngularRate (omega_i, rad/s) -------- */
#define VIO_CAN_VECTOR_X_START 8u
#define VIO_CAN_VECTOR_Y_START 24u
#define VIO_CAN_VECTOR_Z_START 40u
#define VIO_CAN_VECTOR_LEN 16u /* int16, 0.001 units: +-32.767 */

struct vio_can_velocity {
  uint8_t seq;
  double vel_x_mps, vel_y_mps, vel_z_mps; /* world frame */
};
struct vio_can_angular_rate {
  uint8_t seq;
  double rate_x_rps, rate_y_rps, rate_z_rps; /* body frame, bias-corrected gyro */
};

static inline unsigned vio_can_vector_encode_(uint8_t seq, double x, double y, double z, uint8_t data[8]) {
  bool c1 = false;
  bool c2 = false;
  bool c3 = false;
  vio_can_zero(data, 8u);
  vio_can_set_u(data, VIO_CAN_SEQ_START, VIO_CAN_SEQ_LEN, seq);
  vio_can_set_s(data, VIO_CAN_VECTOR_X_START, VIO_CAN_VECTOR_LEN, vio_can_quantize_s(x, VIO_CAN_SCALE_MM, VIO_CAN_VECTOR_LEN, &c1));
  vio_can_set_s(data, VIO_CAN_VECTOR_Y_START, VIO_CAN_VECTOR_LEN, vio_can_quantize_s(y, VIO_CAN_SCALE_MM, VIO_CAN_VECTOR_LEN, &c2));
  vio_can_set_s(data, VIO_CAN_VECTOR_Z_START, VIO_CAN_VECTOR_LEN, vio_can_quantize_s(z, VIO_CAN_SCALE_MM, VIO_CAN_VECTOR_LEN, &c3));
  return (c1 ? 1u << 1 : 0u) | (c2 ? 1u << 2 : 0u) | (c3 ? 1u << 3 : 0u);
}
static inline double vio_can_vector_get_(const uint8_t data[8], unsigned start) {
  return vio_can_dequantize_s(vio_can_get_s(data, start, VIO_CAN_VECTOR_LEN), VIO_CAN_SCALE_MM, VIO_CAN_VECTOR_LEN);
}

static inline unsigned vio_can_velocity_encode(const struct vio_can_velocity *in, uint8_t data[8]) {
  return vio_can_vector_encode_(in->seq, in->vel_x_mps, in->vel_y_mps, in->vel_z_mps, data);
}
static inline void vio_can_velocity_decode(const uint8_t data[8], struct vio_can_velocity *out) {
  out->seq = VIO_CAN_CAST(uint8_t, vio_can_get_u(data, VIO_CAN_SEQ_START, VIO_CAN_SEQ_LEN));
  out->vel_x_mps = vio_can_vector_get_(data, VIO_CAN_VECTOR_X_START);
  out->vel_y_mps = vio_can_vector_get_(data, VIO_CAN_VECTOR_Y_START);
  out->vel_z_mps = vio_can_vector_get_(data, VIO_CAN_VECTOR_Z_START);
}
static inline unsigned vio_can_angular_rate_encode(const struct vio_can_angular_rate *in, uint8_t data[8]) {
  return vio_can_vector_encode_(in->seq, in->rate_x_rps, in->rate_y_rps, in->rate_z_rps, data);
}
static inline void vio_can_angular_rate_decode(const uint8_t data[8], struct vio_can_angular_rate *out) {
  out->seq = VIO_CAN_CAST(uint8_t, vio_can_get_u(data, VIO_CAN_SEQ_START, VIO_CAN_SEQ_LEN));
  out->rate_x_rps = vio_can_vector_get_(data, VIO_CAN_VECTOR_X_START);
  out->rate_y_rps = vio_can_vector_get_(data, VIO_CAN_VECTOR_Y_START);
  out->rate_z_rps = vio_can_vector_get_(data, VIO_CAN_VECTOR_Z_START);
}

/* ---- base+0x10 VIO_PoseFD: one 64-byte CAN FD frame (BRS) with the whole epoch --------------- */
#define VIO_CAN_FD_STATUS_START 8u /* 3 bits */
#define VIO_CAN_FD_IMU_ONLY_START 11u
#define VIO_CAN_FD_SATURATED_START 12u /* bits 13..15 reserved */
#define VIO_CAN_FD_RESET_COUNTER_START 16u
#define VIO_CAN_FD_TRACKED_FEATURES_START 24u
#define VIO_CAN_FD_INLIERS_START 32u /* bits 40..63 reserved */
#define VIO_CAN_FD_TIMESTAMP_START 64u /* 64 bit, us: does not wrap */
#define VIO_CAN_FD_POSITION_X_START 128u /* int32 0.001 m, then Y at 160, Z at 192 */
#define VIO_CAN_FD_QUAT_X_START 224u     /* int16 1/32767, then Y 240, Z 256, W 272 */
#define VIO_CAN_FD_VEL_X_START 288u      /* int16 0.001 m/s, then Y 304, Z 320 */
#define VIO_CAN_FD_RATE_X_START 336u     /* int16 0.001 rad/s, then Y 352, Z 368 */
#define VIO_CAN_FD_POSITION_SIGMA_START 384u /* uint16 0.001 m */
#define VIO_CAN_FD_YAW_SIGMA_START 400u      /* uint16 0.01 deg */
#define VIO_CAN_FD_ROLL_PITCH_SIGMA_START 416u /* uint16 0.01 deg; bits 432..511 reserved */

struct vio_can_pose_fd {
  uint8_t seq;
  uint8_t status;
  bool imu_only;
  bool saturated;
  uint8_t reset_counter;
  unsigned tracked_features;
  unsigned inliers;
  uint64_t timestamp_us;
  double position_m[3];  /* x y z, world */
  double q[4];           /* x y z w, q_w_i; encode normalises and makes w >= 0 */
  double vel_mps[3];     /* world */
  double rate_rps[3];    /* body */
  double position_sigma_m;
  double yaw_sigma_deg;
  double roll_pitch_sigma_deg;
};

/* Result bits: 1 status, 2 counts, 3 position, 4 velocity, 5 rate, 6 sigmas (any component). */
static inline unsigned vio_can_pose_fd_encode(const struct vio_can_pose_fd *in, uint8_t data[64]) {
  static const unsigned qstart[4] = {VIO_CAN_FD_QUAT_X_START, VIO_CAN_FD_QUAT_X_START + 16u,
                                     VIO_CAN_FD_QUAT_X_START + 32u, VIO_CAN_FD_QUAT_X_START + 48u};
  bool c_status = false;
  bool c_count = false;
  bool c_pos = false;
  bool c_vel = false;
  bool c_rate = false;
  bool c_sigma = false;
  uint8_t status = in->status;
  unsigned k;
  if (status > 7u) {
    status = VIO_CAN_STATUS_LOST;
    c_status = true;
  }
  vio_can_zero(data, 64u);
  vio_can_set_u(data, VIO_CAN_SEQ_START, VIO_CAN_SEQ_LEN, in->seq);
  vio_can_set_u(data, VIO_CAN_FD_STATUS_START, 3u, status);
  vio_can_set_u(data, VIO_CAN_FD_IMU_ONLY_START, 1u, in->imu_only ? 1u : 0u);
  vio_can_set_u(data, VIO_CAN_FD_RESET_COUNTER_START, 8u, in->reset_counter);
  vio_can_set_u(data, VIO_CAN_FD_TRACKED_FEATURES_START, 8u, vio_can_count_u8(in->tracked_features, &c_count));
  vio_can_set_u(data, VIO_CAN_FD_INLIERS_START, 8u, vio_can_count_u8(in->inliers, &c_count));
  vio_can_set_u(data, VIO_CAN_FD_TIMESTAMP_START, 64u, in->timestamp_us);
  for (k = 0; k < 3u; ++k) {
    vio_can_set_s(data, VIO_CAN_FD_POSITION_X_START + 32u * k, 32u,
                  vio_can_quantize_s(in->position_m[k], VIO_CAN_SCALE_MM, 32u, &c_pos));
    vio_can_set_s(data, VIO_CAN_FD_VEL_X_START + 16u * k, 16u,
                  vio_can_quantize_s(in->vel_mps[k], VIO_CAN_SCALE_MM, 16u, &c_vel));
    vio_can_set_s(data, VIO_CAN_FD_RATE_X_START + 16u * k, 16u,
                  vio_can_quantize_s(in->rate_rps[k], VIO_CAN_SCALE_MM, 16u, &c_rate));
  }
  vio_can_quat_put_(data, qstart, 16u, VIO_CAN_SCALE_QUAT16, in->q[0], in->q[1], in->q[2], in->q[3]);
  vio_can_set_u(data, VIO_CAN_FD_POSITION_SIGMA_START, 16u,
                vio_can_quantize_u(in->position_sigma_m, VIO_CAN_SCALE_MM, 16u, &c_sigma));
  vio_can_set_u(data, VIO_CAN_FD_YAW_SIGMA_START, 16u,
                vio_can_quantize_u(in->yaw_sigma_deg, VIO_CAN_SCALE_CENTIDEG, 16u, &c_sigma));
  vio_can_set_u(data, VIO_CAN_FD_ROLL_PITCH_SIGMA_START, 16u,
                vio_can_quantize_u(in->roll_pitch_sigma_deg, VIO_CAN_SCALE_CENTIDEG, 16u, &c_sigma));
  {
    const unsigned flags = (c_status ? 1u << 1 : 0u) | (c_count ? 1u << 2 : 0u) | (c_pos ? 1u << 3 : 0u) |
                           (c_vel ? 1u << 4 : 0u) | (c_rate ? 1u << 5 : 0u) | (c_sigma ? 1u << 6 : 0u);
    vio_can_set_u(data, VIO_CAN_FD_SATURATED_START, 1u, (in->saturated || flags != 0u) ? 1u : 0u);
    return flags;
  }
}

static inline void vio_can_pose_fd_decode(const uint8_t data[64], struct vio_can_pose_fd *out) {
  unsigned k;
  out->seq = VIO_CAN_CAST(uint8_t, vio_can_get_u(data, VIO_CAN_SEQ_START, VIO_CAN_SEQ_LEN));
  out->status = VIO_CAN_CAST(uint8_t, vio_can_get_u(data, VIO_CAN_FD_STATUS_START, 3u));
  out->imu_only = vio_can_get_u(data, VIO_CAN_FD_IMU_ONLY_START, 1u) != 0u;
  out->saturated = vio_can_get_u(data, VIO_CAN_FD_SATURATED_START, 1u) != 0u;
  out->reset_counter = VIO_CAN_CAST(uint8_t, vio_can_get_u(data, VIO_CAN_FD_RESET_COUNTER_START, 8u));
  out->tracked_features = VIO_CAN_CAST(unsigned, vio_can_get_u(data, VIO_CAN_FD_TRACKED_FEATURES_START, 8u));
  out->inliers = VIO_CAN_CAST(unsigned, vio_can_get_u(data, VIO_CAN_FD_INLIERS_START, 8u));
  out->timestamp_us = vio_can_get_u(data, VIO_CAN_FD_TIMESTAMP_START, 64u);
  for (k = 0; k < 3u; ++k) {
    out->position_m[k] = vio_can_dequantize_s(vio_can_get_s(data, VIO_CAN_FD_POSITION_X_START + 32u * k, 32u), VIO_CAN_SCALE_MM, 32u);
    out->vel_mps[k] = vio_can_dequantize_s(vio_can_get_s(data, VIO_CAN_FD_VEL_X_START + 16u * k, 16u), VIO_CAN_SCALE_MM, 16u);
    out->rate_rps[k] = vio_can_dequantize_s(vio_can_get_s(data, VIO_CAN_FD_RATE_X_START + 16u * k, 16u), VIO_CAN_SCALE_MM, 16u);
  }
  for (k = 0; k < 4u; ++k) {
    out->q[k] = vio_can_dequantize_s(vio_can_get_s(data, VIO_CAN_FD_QUAT_X_START + 16u * k, 16u), VIO_CAN_SCALE_QUAT16, 16u);
  }
  out->position_sigma_m = vio_can_dequantize_u(vio_can_get_u(data, VIO_CAN_FD_POSITION_SIGMA_START, 16u), VIO_CAN_SCALE_MM, 16u);
  out->yaw_sigma_deg = vio_can_dequantize_u(vio_can_get_u(data, VIO_CAN_FD_YAW_SIGMA_START, 16u), VIO_CAN_SCALE_CENTIDEG, 16u);
  out->roll_pitch_sigma_deg = vio_can_dequantize_u(vio_can_get_u(data, VIO_CAN_FD_ROLL_PITCH_SIGMA_START, 16u), VIO_CAN_SCALE_CENTIDEG, 16u);
}

/* ---- inbound: base+0x20 VIO_Command, base+0x21 VIO_CommandAck, base+0x22 VIO_WheelSpeed ----- */
enum vio_can_command_code {
  VIO_CAN_COMMAND_RESET = 1,      /* reset and re-initialise the estimator */
  VIO_CAN_COMMAND_SET_ORIGIN = 2  /* make the current pose the world origin */
};
enum vio_can_command_result {
  VIO_CAN_RESULT_ACCEPTED = 0,
  VIO_CAN_RESULT_UNKNOWN_COMMAND = 1,
  VIO_CAN_RESULT_REJECTED = 2, /* not possible in the current state (e.g. set origin while lost) */
  VIO_CAN_RESULT_MALFORMED = 3 /* frame too short (DLC < 2) */
};

struct vio_can_command {
  uint8_t command; /* enum vio_can_command_code */
  uint8_t token;   /* chosen by the sender, echoed in the ack */
};
struct vio_can_command_ack {
  uint8_t command; /* echoed */
  uint8_t token;   /* echoed */
  uint8_t result;  /* enum vio_can_command_result */
};
struct vio_can_wheel_speed {
  double speed_mps;     /* int16 0.001 m/s, forward positive */
  double yaw_rate_rps;  /* int16 0.0001 rad/s, counter-clockwise seen from above positive */
  uint8_t counter;      /* +1 per frame, wrapping: gaps show lost frames */
};

static inline unsigned vio_can_command_encode(const struct vio_can_command *in, uint8_t data[8]) {
  vio_can_zero(data, 8u);
  vio_can_set_u(data, 0u, 8u, in->command);
  vio_can_set_u(data, 8u, 8u, in->token);
  return 0u;
}
static inline void vio_can_command_decode(const uint8_t data[8], struct vio_can_command *out) {
  out->command = VIO_CAN_CAST(uint8_t, vio_can_get_u(data, 0u, 8u));
  out->token = VIO_CAN_CAST(uint8_t, vio_can_get_u(data, 8u, 8u));
}
static inline unsigned vio_can_command_ack_encode(const struct vio_can_command_ack *in, uint8_t data[8]) {
  vio_can_zero(data, 8u);
  vio_can_set_u(data, 0u, 8u, in->command);
  vio_can_set_u(data, 8u, 8u, in->token);
  vio_can_set_u(data, 16u, 8u, in->result);
  return 0u;
}
static inline void vio_can_command_ack_decode(const uint8_t data[8], struct vio_can_command_ack *out) {
  out->command = VIO_CAN_CAST(uint8_t, vio_can_get_u(data, 0u, 8u));
  out->token = VIO_CAN_CAST(uint8_t, vio_can_get_u(data, 8u, 8u));
  out->result = VIO_CAN_CAST(uint8_t, vio_can_get_u(data, 16u, 8u));
}
static inline unsigned vio_can_wheel_speed_encode(const struct vio_can_wheel_speed *in, uint8_t data[8]) {
  bool c1 = false;
  bool c2 = false;
  vio_can_zero(data, 8u);
  vio_can_set_s(data, 0u, 16u, vio_can_quantize_s(in->speed_mps, VIO_CAN_SCALE_MM, 16u, &c1));
  vio_can_set_s(data, 16u, 16u, vio_can_quantize_s(in->yaw_rate_rps, VIO_CAN_SCALE_YAW_RATE, 16u, &c2));
  vio_can_set_u(data, 32u, 8u, in->counter);
  return (c1 ? 1u << 0 : 0u) | (c2 ? 1u << 1 : 0u);
}
static inline void vio_can_wheel_speed_decode(const uint8_t data[8], struct vio_can_wheel_speed *out) {
  out->speed_mps = vio_can_dequantize_s(vio_can_get_s(data, 0u, 16u), VIO_CAN_SCALE_MM, 16u);
  out->yaw_rate_rps = vio_can_dequantize_s(vio_can_get_s(data, 16u, 16u), VIO_CAN_SCALE_YAW_RATE, 16u);
  out->counter = VIO_CAN_CAST(uint8_t, vio_can_get_u(data, 32u, 8u));
}

#endif /* VIO_CAN_H */
