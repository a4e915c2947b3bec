#pragma once
// The board configuration of vio-firmware (`vio-firmware --config FILE`): one YAML file with the
// sections sensors, calibration, estimator, threads, can, logging and stats. Reference of every key
// (type, default, meaning): docs/config.md; commented examples: firmware/config/boards/.
//
// Strict, unlike the calibration readers: a robot must not run on a typo, so an unknown key is an
// error that names it and lists the valid keys of its section; a wrong type, a value out of range or
// a missing required key is a ConfigError naming file, line, key path and what was expected. Every
// key is optional except where docs/config.md says otherwise; an absent key keeps its default.
// Relative calibration paths resolve against the folder of the configuration file.
//
// Startup-time code: allocates and throws freely.
#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "vio/core/estimator/smoother_config.hpp"
#include "vio/core/frontend/front_end_config.hpp"
#include "vio/firmware/config_error.hpp"
#include "vio/firmware/kalibr_camchain.hpp"
#include "vio/firmware/kalibr_imu.hpp"
#include "vio/hal/camera.hpp"

namespace vio::firmware {

enum class CameraDriver : std::uint8_t { v4l2, replay };
enum class ImuDriver : std::uint8_t { icm42688, adis16448, hid, replay };

struct CameraSensorConfig {
  CameraDriver driver = CameraDriver::v4l2;
  std::string device = "/dev/video0";
  int width_px = 752;
  int height_px = 480;
  double rate_hz = 20.0;
  hal::PixelFormat pixel_format = hal::PixelFormat::grey8;
  int buffers = 4;              // V4L2 mmap buffers in the driver's pool
  bool auto_exposure = true;
  int exposure_us = 5000;       // used when auto_exposure is false
};

// A GPIO line by chip name (libgpiod: "gpiochip0") and line offset; chip empty = not used.
struct GpioLineConfig {
  std::string chip;
  int line = -1;
};

struct ImuSensorConfig {
  ImuDriver driver = ImuDriver::icm42688;
  std::string device = "/dev/spidev0.0";
  GpioLineConfig data_ready;  // interrupt line of the IMU's data-ready pin; empty = poll the FIFO
  double rate_hz = 200.0;
  // Body (IMU frame i) axis k = sign * sensor axis |axis_map[k]| - 1 (1 = x, 2 = y, 3 = z), e.g.
  // {1, -2, -3} for a chip mounted upside down about x. Always a proper rotation (det +1).
  std::array<int, 3> axis_map{1, 2, 3};
  // Full scale per axis as configured in the device (the icm42688 driver sets +-2000 dps, +-16 g);
  // readings at it are saturated and the estimator leaves them out. 0 = not checked.
  double gyro_range_dps = 2000.0;
  double accel_range_g = 16.0;
};

struct SensorsConfig {
  CameraSensorConfig camera;
  ImuSensorConfig imu;
};

// Each source is either a file (path as written and resolved) or inline in the configuration.
struct CalibrationConfig {
  std::string camchain_file;  // resolved path of the Kalibr camchain-imucam.yaml; empty if inline/none
  std::string imu_file;       // resolved path of the Kalibr imu.yaml; empty if inline/none
  std::optional<KalibrCamchain> camchain;
  std::optional<KalibrImu> imu;
};

// One thread's placement: cpu -1 = any CPU; priority 1..99 = SCHED_FIFO, 0 = SCHED_OTHER.
struct ThreadPlacement {
  int cpu = -1;
  int priority = 0;
};

struct ThreadsConfig {
  ThreadPlacement imu{-1, 80};
  ThreadPlacement camera{-1, 70};
  ThreadPlacement frontend{-1, 65};
  ThreadPlacement estimator{-1, 60};
  ThreadPlacement publisher{-1, 78};
  // The CAN receive thread (commands, wheel speeds): below the publisher, whose IMU-to-CAN path must
  // never wait for it; it sleeps in receive() and wakes for each received frame (50 Hz of wheel speeds).
  ThreadPlacement can_rx{-1, 77};
  ThreadPlacement health{-1, 0};
};

// The CAN pose protocol (firmware/can/README.md, vio.dbc). Rates are in Hz of pose epochs; each must
// divide the IMU rate (an epoch is one IMU sample).
struct CanConfig {
  bool enabled = true;
  std::string interface = "can0";
  std::uint32_t bitrate = 1'000'000;        // informative: the interface is set up by ip-link/networkd
  bool fd = false;                          // also send VIO_PoseFD (64-byte CAN FD frame)
  std::uint32_t data_bitrate = 2'000'000;   // informative, CAN FD data phase
  bool classic = true;                      // send the classic frames (VIO_State ... VIO_AngularRate)
  std::uint32_t base_id = 0x300;            // 11-bit; at most 0x7DD (base + 0x22 fits)
  double pose_rate_hz = 200.0;              // State, PositionX/Y/Z, Orientation (and PoseFD)
  double twist_rate_hz = 50.0;              // Velocity, AngularRate; 0 = never
  bool commands = true;                     // accept VIO_Command (reset, set origin), answer VIO_CommandAck
  bool wheel_speed = false;                 // receive VIO_WheelSpeed (counted, to the wheel-speed observer)
};

struct LoggingConfig {
  bool quiet = false;                 // print only errors (as --quiet)
  double max_messages_per_s = 10.0;   // rate limit of the non-real-time log
};

// How the estimator starts (VisualInertialEstimatorConfig): from rest when it can; while moving
// from the first frames (structure from motion + visual-inertial alignment); failing both within
// moving_start_after_s, with wide priors.
struct InitializationConfig {
  bool dynamic = true;
  double dynamic_window_s = 1.5;         // VisualInertialInitializerConfig::min_window_s
  double dynamic_frame_spacing_s = 0.2;  // VisualInertialInitializerConfig::min_frame_spacing_s
  double moving_start_after_s = 3.0;     // 0: never
};

struct StatsConfig {
  std::string out;          // statistics JSON path when --stats-out is not given; empty = none
  double interval_s = 0.0;  // also rewrite it every interval_s while running; 0 = at exit and SIGUSR1
};

struct FirmwareConfig {
  std::string source;  // the file it came from, for messages ("<defaults>" when none)
  SensorsConfig sensors;
  CalibrationConfig calibration;
  core::FrontEndConfig frontend;
  core::SmootherConfig smoother;
  InitializationConfig initialization;
  ThreadsConfig threads;
  CanConfig can;
  LoggingConfig logging;
  StatsConfig stats;
};

// base_dir: where relative calibration paths start (the configuration file's folder).
FirmwareConfig parse_firmware_config(std::string_view yaml_text, const std::string& source_name,
                                     const std::filesystem::path& base_dir);
FirmwareConfig load_firmware_config(const std::filesystem::path& file);

// The resolved configuration as YAML with every key (what --check-config prints). Parsing it again
// gives the same configuration (inline calibration is printed inline, files by resolved path).
std::string to_yaml(const FirmwareConfig& config);

// Every key the parser accepts (dotted path), its type as docs/config.md spells it, and its default
// as printed by to_yaml. calibration.camchain / calibration.imu have type "path|mapping", default "".
struct ConfigKeyInfo {
  std::string path;
  std::string type;
  std::string default_value;
  std::vector<std::string> choices;  // the accepted names of an "enum"
};
std::vector<ConfigKeyInfo> firmware_config_keys();

// Classic-frame epoch divider for a rate: imu_rate_hz / rate_hz (0 for rate 0). The parser checks that
// it is a whole number.
std::uint16_t epoch_divider(double imu_rate_hz, double rate_hz);

std::string_view to_string(CameraDriver d);
std::string_view to_string(ImuDriver d);

}  // namespace vio::firmware
