#include "replay_sources.hpp"

#include <exception>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "exit_codes.hpp"
#include "vio/drivers/replay/euroc_dataset.hpp"
#include "vio/drivers/replay/replay_camera.hpp"
#include "vio/drivers/replay/replay_clock.hpp"
#include "vio/drivers/replay/replay_imu.hpp"
#include "replay_can_input.hpp"
#include "vio/firmware/candump_log_bus.hpp"
#include "vio/firmware/candump_log_reader.hpp"
#include "vio/rt/clock.hpp"

namespace vio::firmware {
namespace {

class ReplaySources final : public SensorSources {
 public:
  ReplaySources(std::shared_ptr<const drivers::EurocDataset> dataset, ReplayCalibration calibration,
                const CliOptions& options)
      : dataset_(std::move(dataset)),
        calibration_(std::move(calibration)),
        options_(options),
        clock_(clock_options(options.speed)),
        imu_(dataset_, clock_),
        camera_(dataset_, clock_, camera_options(*dataset_, calibration_)) {}

  // The CAN log is opened after the rest, so a bad dataset leaves no empty log behind.
  void open_can_log(const std::string& interface) {
    can_ = std::make_unique<CandumpLogBus>(options_.can_log, clock_, interface);
  }

  // Before the IMU starts: at max speed the input holds the IMU back at each frame's stamp.
  void open_can_input(std::vector<hal::CanFrame> frames) {
    can_in_ = std::make_unique<ReplayCanInput>(std::move(frames), clock_);
  }

  hal::Imu& imu() override { return imu_; }
  hal::Camera& camera() override { return camera_; }
  hal::CanBus* can_bus() override { return can_.get(); }
  hal::CanBus* can_input() override { return can_in_.get(); }
  const ReplayCalibration& calibration() const override { return calibration_; }
  bool paced() const override { return options_.speed > 0.0; }
  bool lossless() const override { return options_.speed <= 0.0; }
  std::string describe() const override {
    return "replaying " + options_.replay_dir + " at " +
           (options_.speed > 0.0 ? std::to_string(options_.speed) + "x" : std::string("max speed")) + " (" +
           std::to_string(dataset_->imu().size()) + " IMU samples, " + std::to_string(dataset_->cam0().frames().size()) +
           " frames of " + (calibration_.cam1 ? "cam0+cam1, stereo)" : "cam0)");
  }
  std::string start_failure_detail() const override { return ""; }
  double data_span_s(const SensorPipelineStats& ps, double /*wall_s*/) const override {
    const auto& imu = dataset_->imu();
    if (imu.empty() || ps.imu_processed == 0) return 0.0;
    return static_cast<double>(imu[ps.imu_processed - 1].t_ns - imu.front().t_ns) * 1e-9;
  }
  bool flush_can() override { return can_ == nullptr || can_->flush(); }
  std::string can_summary() const override {
    if (!can_) return "";
    return "can log: " + std::to_string(can_->lines_written()) + " frames -> " + options_.can_log;
  }

 private:
  // Stereo when the dataset and the calibration both have cam1 (cam1 is dropped otherwise, so the
  // estimator is told the truth); --mono forces cam0 only.
  drivers::ReplayCameraOptions camera_options(const drivers::EurocDataset& ds, ReplayCalibration& cal) const {
    drivers::ReplayCameraOptions o;
    o.stereo = !options_.mono && cal.cam1.has_value() && ds.camera_count() >= 2;
    if (!o.stereo) cal.cam1.reset();
    return o;
  }
  static drivers::ReplayClockOptions clock_options(double speed) {
    drivers::ReplayClockOptions o;
    o.speed = speed > 0.0 ? speed : drivers::ReplayClockOptions::kMaxSpeed;
    o.max_imu_lead_ns = 100 * rt::kNsPerMs;
    return o;
  }

  std::shared_ptr<const drivers::EurocDataset> dataset_;
  ReplayCalibration calibration_;
  CliOptions options_;
  drivers::ReplayClock clock_;
  drivers::ReplayImu imu_;
  drivers::ReplayCamera camera_;
  std::unique_ptr<CandumpLogBus> can_;
  std::unique_ptr<ReplayCanInput> can_in_;
};

}  // namespace

SourcesResult make_replay_sources(const FirmwareConfig& config, const CliOptions& options) {
  SourcesResult r;
  std::shared_ptr<const drivers::EurocDataset> dataset;
  try {
    dataset = std::make_shared<const drivers::EurocDataset>(drivers::EurocDataset::open(options.replay_dir));
  } catch (const std::exception& e) {
    r.exit_code = kExitInput;
    r.error = e.what();
    return r;
  }
  // The configuration's calibration, when it has one, replaces the dataset's sensor.yaml files.
  ReplayCalibration calibration;
  try {
    calibration = resolve_replay_calibration(config, dataset->mav0());
  } catch (const std::exception& e) {
    r.exit_code = kExitInput;
    r.error = e.what();
    return r;
  }
  // --can-in is read before anything is created, so a bad log leaves no empty --can-log behind.
  CandumpLog can_in;
  if (!options.can_in.empty()) {
    try {
      can_in = read_candump_log(options.can_in);
    } catch (const std::exception& e) {
      r.exit_code = kExitInput;
      r.error = std::string("--can-in: ") + e.what();
      return r;
    }
  }
  auto sources = std::make_unique<ReplaySources>(dataset, calibration, options);
  if (!options.can_in.empty()) sources->open_can_input(std::move(can_in.frames));
  if (!options.can_log.empty()) {
    try {
      sources->open_can_log(config.can.interface);
    } catch (const std::exception& e) {
      r.exit_code = kExitInput;
      r.error = std::string("--can-log: ") + e.what();
      return r;
    }
  }
  r.sources = std::move(sources);
  return r;
}

}  // namespace vio::firmware
