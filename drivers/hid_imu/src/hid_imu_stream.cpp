#include "vio/drivers/hid_imu/hid_imu_stream.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace vio::drivers {
namespace {

void validate(const HidImuStreamConfig& c) {
  const auto& R = c.R_i_s;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      double dot = 0.0;
      for (int k = 0; k < 3; ++k) {
        dot += R[static_cast<std::size_t>(3 * i + k)] * R[static_cast<std::size_t>(3 * j + k)];
      }
      if (!std::isfinite(dot) || std::fabs(dot - (i == j ? 1.0 : 0.0)) > 1e-6) {
        throw std::invalid_argument("HidImuStream: R_i_s is not orthonormal (row " + std::to_string(i) + " . row " +
                                    std::to_string(j) + " = " + std::to_string(dot) + ")");
      }
    }
  }
  const double det = R[0] * (R[4] * R[8] - R[5] * R[7]) - R[1] * (R[3] * R[8] - R[5] * R[6]) +
                     R[2] * (R[3] * R[7] - R[4] * R[6]);
  if (det < 0.0) {
    throw std::invalid_argument("HidImuStream: R_i_s is a reflection (det -1), not a rotation");
  }
  if (c.fixed_latency_ns < 0) {
    throw std::invalid_argument("HidImuStream: fixed_latency_ns must be >= 0");
  }
}

}  // namespace

HidImuStream::HidImuStream(HidImuStreamConfig config) : config_(config), clock_((validate(config), config.clock)) {}

void HidImuStream::set_device_config(const HidImuDeviceConfig& device) noexcept {
  gyro_scale_ = static_cast<double>(device.gyro_scale_nrad_s) * 1e-9;
  accel_scale_ = static_cast<double>(device.accel_scale_nm_s2) * 1e-9;
  have_device_ = true;
}

void HidImuStream::restart() noexcept {
  have_last_ = false;
  clock_.reset();
}

hal::IoStatus HidImuStream::push(std::span<const std::uint8_t> report, std::int64_t host_ns,
                                 hal::ImuSample& out) noexcept {
  if (!have_device_) {
    return hal::IoStatus::not_started;
  }
  HidImuRawSample raw;
  const HidImuDecode d = decode_hid_imu_sample(report, raw);
  if (d == HidImuDecode::wrong_report_id) {
    ++stats_.other_reports;
    return hal::IoStatus::timeout;
  }
  if (d != HidImuDecode::ok) {
    ++stats_.rejected;
    return hal::IoStatus::bad_data;
  }
  if (have_last_) {
    const auto dc = static_cast<std::uint16_t>(raw.counter - last_counter_);
    const std::uint32_t dt_us = raw.device_time_us - last_time_us_;
    if (dc == 0) {
      ++stats_.rejected;  // the same sample again
      return hal::IoStatus::bad_data;
    }
    if (dc >= 0x8000U || dt_us == 0 || dt_us >= 0x8000'0000U) {
      ++stats_.device_restarts;
      restart();
    } else {
      stats_.dropped += dc - 1U;
      seq_ += dc;
      device_us_ += static_cast<std::int64_t>(dt_us);
    }
  }
  if (!have_last_) {
    // New baseline; seq continues (+1 unless this is the very first sample).
    if (have_seq_) {
      ++seq_;
    }
    have_seq_ = true;
    device_us_ = raw.device_time_us;
    have_last_ = true;
  }
  last_counter_ = raw.counter;
  last_time_us_ = raw.device_time_us;

  const std::int64_t device_ns = device_us_ * 1000;
  if (!clock_.observe(device_ns, host_ns)) {
    ++stats_.clock_jumps;
  }
  const auto& R = config_.R_i_s;
  out.t_ns = device_ns;
  out.seq = seq_;
  for (std::size_t r = 0; r < 3; ++r) {
    double g = 0.0;
    double a = 0.0;
    for (std::size_t c = 0; c < 3; ++c) {
      g += R[3 * r + c] * static_cast<double>(raw.gyro[c]);
      a += R[3 * r + c] * static_cast<double>(raw.accel[c]);
    }
    out.gyro_rps[r] = g * gyro_scale_;
    out.accel_mps2[r] = a * accel_scale_;
  }
  out.temperature_c = raw.temperature_centi_c == kHidImuNoTemperature
                          ? std::numeric_limits<float>::quiet_NaN()
                          : static_cast<float>(raw.temperature_centi_c) * 0.01F;
  if ((raw.flags & kHidImuFlagClipped) != 0) {
    ++stats_.clipped;
  }
  return hal::IoStatus::ok;
}

bool HidImuStream::starts_new_baseline(std::span<const std::uint8_t> report, std::int64_t host_ns) const noexcept {
  HidImuRawSample raw;
  if (!have_last_ || decode_hid_imu_sample(report, raw) != HidImuDecode::ok) {
    return false;
  }
  const auto dc = static_cast<std::uint16_t>(raw.counter - last_counter_);
  const std::uint32_t dt_us = raw.device_time_us - last_time_us_;
  if (dc == 0) {
    return false;  // a duplicate: rejected, no new baseline
  }
  if (dc >= 0x8000U || dt_us == 0 || dt_us >= 0x8000'0000U) {
    return true;
  }
  return clock_.would_reset((device_us_ + static_cast<std::int64_t>(dt_us)) * 1000, host_ns);
}

std::size_t HidImuStream::stamp(std::span<hal::ImuSample> batch) noexcept {
  std::size_t kept = 0;
  for (hal::ImuSample& smp : batch) {
    const std::int64_t t_ns = clock_.to_host_ns(smp.t_ns) - config_.fixed_latency_ns;
    if (have_last_t_ && t_ns <= last_t_ns_) {
      ++stats_.rejected;
      continue;
    }
    have_last_t_ = true;
    last_t_ns_ = t_ns;
    batch[kept] = smp;
    batch[kept].t_ns = t_ns;
    ++kept;
  }
  stats_.samples += kept;
  return kept;
}

}  // namespace vio::drivers
