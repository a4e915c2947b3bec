/* vio_can.h compiled as C99 (-std=c99 -pedantic): every message round-trips, with the edge cases
 * (negative values, saturation, NaN -> invalid, the sign of w, bit placement). Plain C, no test
 * framework; CHECK works with NDEBUG (Release) too. Exit status = number of failed checks. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "vio_can.h"

static int failures = 0;
static int checks = 0;

#define CHECK(cond)                                                     \
  do {                                                                  \
    ++checks;                                                           \
    if (!(cond)) {                                                      \
      ++failures;                                                       \
      fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond); \
    }                                                                   \
  } while (0)
#define CHECK_NEAR(a, b, tol) CHECK(fabs((a) - (b)) <= (tol))

static void test_bit_helpers(void) {
  uint8_t d[8];
  memset(d, 0, sizeof d);
  vio_can_set_u(d, 4u, 12u, 0xABCu); /* crosses a byte boundary: bits 4..15 */
  CHECK(d[0] == 0xC0u && d[1] == 0xABu);
  CHECK(vio_can_get_u(d, 4u, 12u) == 0xABCu);
  vio_can_set_s(d, 20u, 13u, -2);
  CHECK(vio_can_get_s(d, 20u, 13u) == -2);
  CHECK(vio_can_get_u(d, 4u, 12u) == 0xABCu); /* neighbours untouched */
  vio_can_set_s(d, 40u, 24u, -8388608); /* minimum of 24 bits */
  CHECK(vio_can_get_s(d, 40u, 24u) == -8388608);
  vio_can_set_u(d, 0u, 64u, UINT64_C(0x0123456789ABCDEF));
  CHECK(d[0] == 0xEFu && d[7] == 0x01u); /* Intel: least significant byte first */
  CHECK(vio_can_get_u(d, 0u, 64u) == UINT64_C(0x0123456789ABCDEF));
}

static void test_state(void) {
  uint8_t d[8];
  struct vio_can_state in, out;
  memset(&in, 0, sizeof in);
  in.seq = 200u;
  in.timestamp_us = (UINT64_C(1) << 40) + 12345u; /* past the wrap */
  in.status = VIO_CAN_STATUS_INERTIAL_ONLY;
  in.imu_only = true;
  in.reset_counter = 0xA5u;
  in.saturated = true;
  CHECK(vio_can_state_encode(&in, d) == 0u);
  vio_can_state_decode(d, &out);
  CHECK(out.seq == 200u);
  CHECK(out.timestamp_us == 12345u); /* modulo 2^40 */
  CHECK(out.status == 2u && out.imu_only && out.reset_counter == 0xA5u && out.saturated);
  CHECK((d[7] & 0xE0u) == 0u); /* reserved bits 61..63 are 0 */
  in.status = 9u;
  CHECK(vio_can_state_encode(&in, d) == (1u << 2));
  vio_can_state_decode(d, &out);
  CHECK(out.status == VIO_CAN_STATUS_LOST);
  /* Unwrapping: across the wrap forwards and a small step back. */
  CHECK(vio_can_unwrap_timestamp_us((UINT64_C(1) << 40) - 10u, 5u) == (UINT64_C(1) << 40) + 5u);
  CHECK(vio_can_unwrap_timestamp_us((UINT64_C(3) << 40) + 5u, (UINT64_C(1) << 40) - 10u) ==
        (UINT64_C(3) << 40) - 10u);
  CHECK(vio_can_unwrap_timestamp_us(0u, 1000u) == 1000u);
}

static void test_position(void) {
  uint8_t d[8];
  struct vio_can_position_x x, xo;
  struct vio_can_position_y y, yo;
  struct vio_can_position_z z, zo;
  x.seq = 7u;
  x.position_x_m = -1234.5674; /* rounds to -1234.567 */
  x.position_sigma_m = 0.0125; /* half step: away from zero -> 0.013 */
  x.tracked_features = 300u;   /* saturates at 255 */
  CHECK(vio_can_position_x_encode(&x, d) == (1u << 3));
  vio_can_position_x_decode(d, &xo);
  CHECK(xo.seq == 7u);
  CHECK_NEAR(xo.position_x_m, -1234.567, 1e-9);
  CHECK_NEAR(xo.position_sigma_m, 0.013, 1e-12);
  CHECK(xo.tracked_features == 255u);
  CHECK(vio_can_get_s(d, VIO_CAN_POSITION_START, VIO_CAN_POSITION_LEN) == -1234567);

  y.seq = 8u;
  y.position_y_m = 3.0e6; /* beyond +2147 km */
  y.yaw_sigma_deg = NAN;
  y.inliers = 42u;
  CHECK(vio_can_position_y_encode(&y, d) == (1u << 1));
  vio_can_position_y_decode(d, &yo);
  CHECK_NEAR(yo.position_y_m, 2147483.647, 1e-6);
  CHECK(isnan(yo.yaw_sigma_deg));
  CHECK(vio_can_get_u(d, VIO_CAN_POSITION_SIGMA_START, 16u) == 0xFFFFu);
  CHECK(yo.inliers == 42u);

  z.seq = 9u;
  z.position_z_m = NAN;
  z.roll_pitch_sigma_deg = 1000.0; /* beyond 655.34 */
  CHECK(vio_can_position_z_encode(&z, d) == (1u << 2));
  vio_can_position_z_decode(d, &zo);
  CHECK(isnan(zo.position_z_m));
  CHECK(vio_can_get_s(d, VIO_CAN_POSITION_START, 32u) == INT32_MIN);
  CHECK_NEAR(zo.roll_pitch_sigma_deg, 655.34, 1e-9);
  z.position_z_m = -3.0e6;
  z.roll_pitch_sigma_deg = -0.5; /* a negative sigma is invalid, not clamped */
  CHECK(vio_can_position_z_encode(&z, d) == (1u << 1));
  vio_can_position_z_decode(d, &zo);
  CHECK_NEAR(zo.position_z_m, -2147483.647, 1e-6);
  CHECK(isnan(zo.roll_pitch_sigma_deg));
}

static double quat_angle(const double a[4], const double b[4]) {
  double dot = 0.0, na = 0.0, nb = 0.0;
  int k;
  for (k = 0; k < 4; ++k) {
    dot += a[k] * b[k];
    na += a[k] * a[k];
    nb += b[k] * b[k];
  }
  dot = fabs(dot) / sqrt(na * nb);
  return 2.0 * acos(dot > 1.0 ? 1.0 : dot);
}

static void test_orientation(void) {
  uint8_t d[8];
  struct vio_can_orientation in, out;
  double worst = 0.0;
  int i;
  /* A rotation of 170 deg about (1, 2, -2)/3 given with w < 0: the sender flips it to w >= 0. */
  const double h = 0.5 * 170.0 * 3.14159265358979323846 / 180.0;
  in.seq = 3u;
  in.qx = -sin(h) / 3.0;
  in.qy = -2.0 * sin(h) / 3.0;
  in.qz = 2.0 * sin(h) / 3.0;
  in.qw = -cos(h);
  CHECK(vio_can_orientation_encode(&in, d) == 0u);
  vio_can_orientation_decode(d, &out);
  CHECK(out.seq == 3u);
  CHECK(out.qw > 0.0);
  CHECK(out.qx > 0.0 && out.qy > 0.0 && out.qz < 0.0);
  CHECK_NEAR(out.qw, cos(h), 0.5 / 8191.0 + 1e-12);
  CHECK_NEAR(out.qz, -2.0 * sin(h) / 3.0, 0.5 / 8191.0 + 1e-12);
  /* Not normalised on input: normalised by the encoder. */
  in.qx = 0.0;
  in.qy = 0.0;
  in.qz = 0.0;
  in.qw = 2.0;
  vio_can_orientation_encode(&in, d);
  vio_can_orientation_decode(d, &out);
  CHECK(out.qw == 1.0 && out.qx == 0.0);
  /* NaN or zero quaternion -> all four invalid. */
  in.qx = NAN;
  vio_can_orientation_encode(&in, d);
  vio_can_orientation_decode(d, &out);
  CHECK(isnan(out.qx) && isnan(out.qy) && isnan(out.qz) && isnan(out.qw));
  CHECK(vio_can_get_s(d, VIO_CAN_QUAT_W_START, VIO_CAN_QUAT_LEN) == -8192);
  in.qx = 0.0;
  in.qw = 0.0;
  vio_can_orientation_encode(&in, d);
  vio_can_orientation_decode(d, &out);
  CHECK(isnan(out.qw));
  /* Angle error stays under the README's bound 4 * (0.5 / 8191) rad, also near w = 0 (yaw 180). */
  for (i = 0; i < 20000; ++i) {
    const double yaw = 3.14159265358979323846 * (0.9 + 0.2 * (double)i / 20000.0);
    double a[4], b[4];
    in.qx = 0.01 * sin(0.37 * i);
    in.qy = 0.02 * cos(0.11 * i);
    in.qz = sin(yaw / 2.0);
    in.qw = cos(yaw / 2.0);
    vio_can_orientation_encode(&in, d);
    vio_can_orientation_decode(d, &out);
    a[0] = in.qx; a[1] = in.qy; a[2] = in.qz; a[3] = in.qw;
    b[0] = out.qx; b[1] = out.qy; b[2] = out.qz; b[3] = out.qw;
    if (quat_angle(a, b) > worst) worst = quat_angle(a, b);
  }
  CHECK(worst <= 4.0 * 0.5 / 8191.0);
  printf("orientation worst angle error near yaw 180 deg: %.3g rad (bound %.3g)\n", worst, 2.0 / 8191.0);
}

static void test_vectors(void) {
  uint8_t d[8];
  struct vio_can_velocity v, vo;
  struct vio_can_angular_rate r, ro;
  v.seq = 1u;
  v.vel_x_mps = -0.0005; /* half step, away from zero */
  v.vel_y_mps = 32.768; /* one step past the range: clamps */
  v.vel_z_mps = -100.0;
  CHECK(vio_can_velocity_encode(&v, d) == ((1u << 2) | (1u << 3)));
  vio_can_velocity_decode(d, &vo);
  CHECK_NEAR(vo.vel_x_mps, -0.001, 1e-12);
  CHECK_NEAR(vo.vel_y_mps, 32.767, 1e-12);
  CHECK_NEAR(vo.vel_z_mps, -32.767, 1e-12);
  r.seq = 2u;
  r.rate_x_rps = NAN;
  r.rate_y_rps = -1.5;
  r.rate_z_rps = INFINITY;
  CHECK(vio_can_angular_rate_encode(&r, d) == (1u << 3));
  vio_can_angular_rate_decode(d, &ro);
  CHECK(isnan(ro.rate_x_rps));
  CHECK_NEAR(ro.rate_y_rps, -1.5, 1e-12);
  CHECK_NEAR(ro.rate_z_rps, 32.767, 1e-12);
  CHECK(d[1] == 0x00u && d[2] == 0x80u); /* -32768 little-endian */
}

static void test_pose_fd(void) {
  uint8_t d[64];
  struct vio_can_pose_fd in, out;
  memset(&in, 0, sizeof in);
  in.seq = 99u;
  in.status = VIO_CAN_STATUS_TRACKING;
  in.reset_counter = 4u;
  in.tracked_features = 120u;
  in.inliers = 80u;
  in.timestamp_us = UINT64_C(0x0123456789ABC); /* beyond 40 bits: the FD stamp does not wrap */
  in.position_m[0] = -12.3456;
  in.position_m[1] = 0.0;
  in.position_m[2] = 7.0;
  in.q[0] = 0.0;
  in.q[1] = 0.0;
  in.q[2] = -1.0;
  in.q[3] = -0.0001; /* flipped to w >= 0 */
  in.vel_mps[0] = 1.0;
  in.rate_rps[2] = -0.25;
  in.position_sigma_m = 0.05;
  in.yaw_sigma_deg = 1.5;
  in.roll_pitch_sigma_deg = NAN;
  CHECK(vio_can_pose_fd_encode(&in, d) == 0u);
  vio_can_pose_fd_decode(d, &out);
  CHECK(out.seq == 99u && out.status == 1u && out.reset_counter == 4u);
  CHECK(out.tracked_features == 120u && out.inliers == 80u && !out.saturated && !out.imu_only);
  CHECK(out.timestamp_us == UINT64_C(0x0123456789ABC));
  CHECK_NEAR(out.position_m[0], -12.346, 1e-12);
  CHECK_NEAR(out.position_m[2], 7.0, 1e-12);
  CHECK(out.q[2] > 0.99 && out.q[3] >= 0.0);
  CHECK_NEAR(out.vel_mps[0], 1.0, 1e-12);
  CHECK_NEAR(out.rate_rps[2], -0.25, 1e-12);
  CHECK_NEAR(out.position_sigma_m, 0.05, 1e-12);
  CHECK_NEAR(out.yaw_sigma_deg, 1.5, 1e-12);
  CHECK(isnan(out.roll_pitch_sigma_deg));
  in.vel_mps[1] = 50.0;
  in.inliers = 256u;
  CHECK(vio_can_pose_fd_encode(&in, d) == ((1u << 2) | (1u << 4)));
  vio_can_pose_fd_decode(d, &out);
  CHECK(out.saturated && out.inliers == 255u);
  CHECK_NEAR(out.vel_mps[1], 32.767, 1e-12);
}

static void test_inbound(void) {
  uint8_t d[8];
  struct vio_can_command c = {VIO_CAN_COMMAND_RESET, 200u}, co;
  struct vio_can_command_ack a = {VIO_CAN_COMMAND_SET_ORIGIN, 17u, VIO_CAN_RESULT_REJECTED}, ao;
  struct vio_can_wheel_speed w, wo;
  vio_can_command_encode(&c, d);
  vio_can_command_decode(d, &co);
  CHECK(co.command == 1u && co.token == 200u && d[0] == 1u && d[1] == 200u);
  vio_can_command_ack_encode(&a, d);
  vio_can_command_ack_decode(d, &ao);
  CHECK(ao.command == 2u && ao.token == 17u && ao.result == 2u);
  w.speed_mps = -2.5;
  w.yaw_rate_rps = 4.0; /* beyond 3.2767 */
  w.counter = 255u;
  CHECK(vio_can_wheel_speed_encode(&w, d) == (1u << 1));
  vio_can_wheel_speed_decode(d, &wo);
  CHECK_NEAR(wo.speed_mps, -2.5, 1e-12);
  CHECK_NEAR(wo.yaw_rate_rps, 3.2767, 1e-12);
  CHECK(wo.counter == 255u);
  CHECK(d[0] == 0x3Cu && d[1] == 0xF6u); /* -2500 = 0xF63C */
}

int main(void) {
  test_bit_helpers();
  test_state();
  test_position();
  test_orientation();
  test_vectors();
  test_pose_fd();
  test_inbound();
  printf("%d checks, %d failed\n", checks, failures);
  return failures == 0 ? 0 : 1;
}
