#include "live_sources.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "exit_codes.hpp"
#include "vio/drivers/hid_imu/hid_imu.hpp"
#include "vio/drivers/spi_imu/adis16448.hpp"
#include "vio/drivers/spi_imu/icm42688.hpp"
#include "vio/drivers/socketcan/socketcan_bus.hpp"
#include "vio/drivers/v4l2/v4l2_camera.hpp"
#include "vio/firmware/candump_log_bus.hpp"
#include "vio_can.h"
#include "vio/hal/clock.hpp"
#include "vio/rt/clock.hpp"

namespace vio::firmware {
namespace {

// CLOCK_MONOTONIC, the time base of every live driver, for the --can-log stamps.
class MonotonicClock final : public hal::Clock {
 public:
  std::int64_t now_ns() const override { return rt::monotonic_now_ns(); }
  void sleep_until_ns(std::int64_t t_ns) override { rt::sleep_until_ns(t_ns); }
};

// A failure while building the sources: the exit code and the message.
struct SourceError : std::runtime_error {
  SourceError(int code, const std::string& what) : std::runtime_error(what), exit_code(code) {}
  int exit_code;
};

std::unique_ptr<hal::Camera> make_live_camera(const FirmwareConfig& cfg) {
  const CameraSensorConfig& c = cfg.sensors.camera;
  switch (c.driver) {
    case CameraDriver::v4l2: {
      drivers::V4l2CameraConfig v;
      v.device = c.device;
      v.width = static_cast<std::uint32_t>(c.width_px);
      v.height = static_cast<std::uint32_t>(c.height_px);
      v.format = c.pixel_format;
      v.fps = c.rate_hz;
      v.buffer_count = static_cast<std::uint32_t>(c.buffers);
      v.convert_to_grey8 = true;  // the estimator and the recorder take grey8
      v.auto_exposure = c.auto_exposure ? drivers::ControlMode::on : drivers::ControlMode::off;
      v.exposure_us = c.auto_exposure ? 0 : c.exposure_us;
      v.nominal_exposure_us = c.auto_exposure ? 0 : c.exposure_us;
      try {
        return std::make_unique<drivers::V4l2Camera>(v);
      } catch (const std::invalid_argument& e) {
        throw SourceError(kExitConfig, cfg.source + ": sensors.camera: " + e.what());
      }
    }
    case CameraDriver::replay: break;
  }
  throw SourceError(kExitUsage, cfg.source + ": sensors.camera.driver replay needs --replay DIR");
}

// Body axis k = sign * sensor axis |axis_map[k]| - 1: row k of R_i_s has the sign in that column.
std::array<double, 9> rotation_from_axis_map(const std::array<int, 3>& axis_map) {
  std::array<double, 9> R{};
  for (std::size_t k = 0; k < 3; ++k) {
    const int a = axis_map[k];
    const auto col = static_cast<std::size_t>((a < 0 ? -a : a) - 1);
    R[k * 3 + col] = a < 0 ? -1.0 : 1.0;
  }
  return R;
}

// The one place that maps sensors.imu.driver onto a driver of this build.
std::unique_ptr<hal::Imu> make_live_imu(const FirmwareConfig& cfg) {
  const ImuSensorConfig& c = cfg.sensors.imu;
  const std::string name(to_string(c.driver));
  switch (c.driver) {
    case ImuDriver::hid: {
      drivers::HidImuConfig h;
      h.device = c.device;
      h.stream.R_i_s = rotation_from_axis_map(c.axis_map);
      try {
        return std::make_unique<drivers::HidImu>(h);
      } catch (const std::invalid_argument& e) {
        throw SourceError(kExitConfig, cfg.source + ": sensors.imu: " + e.what());
      }
    }
    case ImuDriver::icm42688:
    case ImuDriver::adis16448: {
      std::optional<drivers::GpiodEdgesConfig> data_ready;
      if (!c.data_ready.chip.empty() && c.data_ready.line >= 0) {
        drivers::GpiodEdgesConfig g;
        g.chip = c.data_ready.chip;
        g.lines = {static_cast<std::uint32_t>(c.data_ready.line)};
        g.edges = drivers::GpioEdgeKind::rising;
        g.consumer = "vio-imu-drdy";
        data_ready = g;
      }
      try {
        if (c.driver == ImuDriver::icm42688) {
          drivers::Icm42688DeviceConfig d;
          d.spi.path = c.device;
          d.imu.odr_hz = static_cast<std::uint32_t>(std::lround(c.rate_hz));
          d.imu.R_i_s = rotation_from_axis_map(c.axis_map);
          d.data_ready = data_ready;
          return drivers::open_icm42688(d);
        }
        // ADIS16448: the internal sample clock is 819.2 Hz decimated by 2^D (datasheet, SMPL_PRD):
        // the nearest such rate to rate_hz (200 Hz -> D = 2, 204.8 Hz).
        drivers::Adis16448DeviceConfig d;
        d.spi.path = c.device;
        const double D = std::round(std::log2(819.2 / c.rate_hz));
        d.imu.decimation_log2 = static_cast<std::uint32_t>(std::clamp(D, 0.0, 6.0));
        d.imu.R_i_s = rotation_from_axis_map(c.axis_map);
        d.data_ready = data_ready;
        return drivers::open_adis16448(d);
      } catch (const std::invalid_argument& e) {
        throw SourceError(kExitConfig, cfg.source + ": sensors.imu: " + e.what());
      } catch (const std::exception& e) {
        throw SourceError(kExitDriver, std::string("IMU did not start: ") + e.what());
      }
    }
    case ImuDriver::replay: break;
  }
  throw SourceError(kExitUsage, cfg.source + ": sensors.imu.driver replay needs --replay DIR");
}

class LiveSources final : public SensorSources {
 public:
  LiveSources(const FirmwareConfig& cfg, const CliOptions& options) : config_(cfg), options_(options) {
    if (cfg.sensors.camera.driver == CameraDriver::replay || cfg.sensors.imu.driver == ImuDriver::replay) {
      throw SourceError(kExitUsage, cfg.source + ": sensors.*.driver replay needs --replay DIR");
    }
    if (!cfg.calibration.camchain || cfg.calibration.camchain->cameras.empty() || !cfg.calibration.imu) {
      throw SourceError(kExitConfig, cfg.source + ": live sensors need calibration.camchain and calibration.imu");
    }
    calibration_.cam0 = cfg.calibration.camchain->cameras.front().calibration;  // T_i_c = T_cam_imu^-1
    calibration_.imu = cfg.calibration.imu->noise;
    imu_ = make_live_imu(cfg);
    camera_ = make_live_camera(cfg);
    if (!options.can_log.empty()) {
      try {
        can_log_ = std::make_unique<CandumpLogBus>(options.can_log, clock_, cfg.can.interface);
      } catch (const std::exception& e) {
        throw SourceError(kExitInput, std::string("--can-log: ") + e.what());
      }
    } else if (cfg.can.enabled) {
      drivers::SocketCanConfig s;
      s.interface = cfg.can.interface;
      s.fd = cfg.can.fd;
      // The kernel passes on only our inbound frames (VIO_Command, VIO_WheelSpeed): the receive
      // thread is not woken by the rest of the bus traffic.
      s.filters = {drivers::CanIdFilter{cfg.can.base_id + VIO_CAN_OFFSET_COMMAND, 0x7FF, false},
                   drivers::CanIdFilter{cfg.can.base_id + VIO_CAN_OFFSET_WHEEL_SPEED, 0x7FF, false}};
      try {
        socket_ = std::make_unique<drivers::SocketCanBus>(s);
      } catch (const std::invalid_argument& e) {
        throw SourceError(kExitConfig, cfg.source + ": can: " + e.what());
      } catch (const std::exception& e) {
        throw SourceError(kExitDriver, std::string("can.interface: ") + e.what());
      }
    }
  }

  hal::Imu& imu() override { return *imu_; }
  hal::Camera& camera() override { return *camera_; }
  hal::CanBus* can_bus() override {
    if (can_log_) return can_log_.get();
    return socket_.get();
  }
  hal::CanBus* can_input() override { return can_log_ ? nullptr : socket_.get(); }
  const ReplayCalibration& calibration() const override { return calibration_; }
  bool paced() const override { return true; }
  bool lossless() const override { return false; }
  std::string describe() const override {
    const auto& s = config_.sensors;
    std::string can = "no CAN";
    if (can_log_) can = "CAN log " + options_.can_log;
    else if (socket_) can = "CAN " + config_.can.interface + (config_.can.fd ? " (FD)" : "");
    return "live: camera " + s.camera.device + " (" + std::string(to_string(s.camera.driver)) + " " +
           std::to_string(s.camera.width_px) + "x" + std::to_string(s.camera.height_px) + "), IMU " + s.imu.device +
           " (" + std::string(to_string(s.imu.driver)) + "), " + can;
  }
  std::string start_failure_detail() const override {
    std::string out;
    if (const auto* h = dynamic_cast<const drivers::HidImu*>(imu_.get()); h != nullptr && !h->last_error().empty()) {
      out += "IMU: " + h->last_error();
    }
    if (const auto* v = dynamic_cast<const drivers::V4l2Camera*>(camera_.get()); v != nullptr) {
      if (const std::string e = v->last_error(); !e.empty()) out += (out.empty() ? "" : "; ") + std::string("camera: ") + e;
    }
    return out;
  }
  // Live sensor time is CLOCK_MONOTONIC: the span is the wall time of the run.
  double data_span_s(const SensorPipelineStats& ps, double wall_s) const override {
    return ps.imu_processed > 0 ? wall_s : 0.0;
  }
  bool flush_can() override { return can_log_ == nullptr || can_log_->flush(); }
  std::string can_summary() const override {
    if (can_log_) return "can log: " + std::to_string(can_log_->lines_written()) + " frames -> " + options_.can_log;
    if (socket_) {
      const hal::CanStats s = socket_->stats();
      return "can " + config_.can.interface + ": " + std::to_string(s.tx_frames) + " frames sent, " +
             std::to_string(s.tx_errors) + " failed";
    }
    return "";
  }

 private:
  FirmwareConfig config_;
  CliOptions options_;
  ReplayCalibration calibration_;
  MonotonicClock clock_;
  std::unique_ptr<hal::Imu> imu_;
  std::unique_ptr<hal::Camera> camera_;
  std::unique_ptr<CandumpLogBus> can_log_;
  std::unique_ptr<drivers::SocketCanBus> socket_;
};

}  // namespace

SourcesResult make_live_sources(const FirmwareConfig& config, const CliOptions& options) {
  SourcesResult r;
  try {
    r.sources = std::make_unique<LiveSources>(config, options);
  } catch (const SourceError& e) {
    r.exit_code = e.exit_code;
    r.error = e.what();
  }
  return r;
}

}  // namespace vio::firmware
