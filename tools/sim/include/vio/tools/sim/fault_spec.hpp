#pragma once
// `--faults SPEC`: sensor faults injected into the simulated recording (ground truth stays clean).
// SPEC is a comma-separated list of key=value; time ranges are "a-b" in seconds from the start of
// the dataset (a <= b), fractions are in [0, 1]. Range keys may repeat.
//   drop=F          each camera frame is missing with probability F (both cameras of a stereo pair)
//   dark=A-B        frames in [A, B] are under-exposed (gain x 0.05)
//   black=A-B       frames in [A, B] are all zero (sensor read-out failure)
//   saturate=A-B    frames in [A, B] are over-exposed (gain x 20, clipped at 255)
//   freeze=A-B      frames in [A, B] repeat the last image before A (stuck driver), new stamps
//   imu_gap=A-B     no IMU rows in [A, B]
//   cam_gap=A-B     no camera frames in [A, B] (missing from the csv, as when the driver delivers
//                   nothing; unlike black, which delivers all-zero frames)
//   jitter_ms=J     camera stamps get uniform noise in [-J, J] ms (clamped to keep them increasing);
//                   the image is still rendered at the true time
//   cam_time_offset_ms=D  every camera stamp is the true mid-exposure time + D ms (D may be negative):
//                   an uncalibrated camera-IMU time offset; the image is still rendered at the true time
//   dup_ts=F        an IMU row repeats the previous row's stamp with probability F (a true duplicate)
//   ooo_ts=F        an IMU row is written after the next one with probability F (out of order)
//   jump_ts=F       an IMU row's stamp jumps kTimestampJumpNs ahead with probability F (a single
//                   forward outlier; the rows after it carry their true stamps again)
//                   The three timestamp faults are isolated events, so a reader can count them: a row
//                   gets one only when the two rows before it are clean, the two after it are written
//                   and outside any imu_gap; the row swapped by ooo_ts stays clean. The dataset is
//                   written with EurocWriterOptions::allow_unordered_timestamps, and EurocDataset
//                   rejects it unless opened with EurocBadTimestamp::skip.
//   imu_saturate=A-B  IMU readings in [A, B] hit full scale (a shock): gyro +-kGyroFullScaleRps,
//                   accel +-kAccelFullScaleMps2, sign alternating per sample
//   imu_stuck=A-B   the gyro's z axis in [A, B] repeats the reading it had just before A (a stuck
//                   axis: a failing MEMS channel or a stale register); the other axes stay live
// All random choices use the seed, so the same seed and spec give the same faults.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace vio::tools {

struct TimeRange {
  double begin_s = 0.0;
  double end_s = 0.0;
  bool contains(double t_s) const { return t_s >= begin_s && t_s <= end_s; }
};

// ADIS16448 full-scale ranges (datasheet rev. C, table 1): +-1000 deg/s, +-18 g.
inline constexpr double kGyroFullScaleRps = 17.453292519943295;
inline constexpr double kAccelFullScaleMps2 = 18.0 * 9.80665;
// Size of a jump_ts outlier: far beyond any sampling jitter (50 IMU periods at 200 Hz).
inline constexpr int64_t kTimestampJumpNs = 250'000'000;

struct FaultSpec {
  double drop = 0.0;
  std::vector<TimeRange> dark, black, saturate, freeze, imu_gap, imu_saturate, imu_stuck, cam_gap;
  double jitter_ms = 0.0;
  double cam_time_offset_ms = 0.0;
  double dup_ts = 0.0;
  double ooo_ts = 0.0;
  double jump_ts = 0.0;

  bool empty() const;
  // True when the spec asks for duplicate, out-of-order or jumping IMU stamps.
  bool has_timestamp_faults() const { return dup_ts > 0.0 || ooo_ts > 0.0 || jump_ts > 0.0; }
};

bool in_any(const std::vector<TimeRange>& ranges, double t_s);

// Throws std::invalid_argument: "--faults: 'key=value': <problem>; expected <form>".
FaultSpec parse_fault_spec(std::string_view spec);

}  // namespace vio::tools
