#pragma once
// IMU interface: one contract for a dataset replay reader, an SPI FIFO driver and a USB HID driver.
// All three deliver batches (a FIFO burst, a HID report, a file chunk), so read() fills a span.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "vio/hal/status.hpp"

namespace vio::hal {

// One IMU measurement in the IMU/body frame i, SI units.
struct ImuSample {
  std::int64_t t_ns = 0;    // sample instant on the monotonic time base (after the driver's
                            // device-to-host clock mapping)
  std::uint64_t seq = 0;    // device sample counter when the device has one, else the driver's;
                            // consecutive samples differ by 1, so a gap means lost samples
  std::array<double, 3> gyro_rps{};    // angular rate of i w.r.t. inertial space, in i, rad/s
  std::array<double, 3> accel_mps2{};  // specific force in i, m/s^2 (+9.81 along +z_i when level
                                       // and at rest, since w has gravity along -z)
  float temperature_c = 0.0F;          // sensor die temperature; NaN when the device has none
};

struct ImuStats {
  std::uint64_t samples = 0;      // samples delivered by read()
  std::uint64_t dropped = 0;      // samples known to be lost (sequence gaps, FIFO overflow)
  std::uint64_t read_errors = 0;  // reads that failed (io_error / no_device)
  std::uint64_t rejected = 0;     // samples the driver discarded as bad_data (CRC, non-finite,
                                  // timestamp not increasing)
};

// Threads: start()/stop() from a control thread while no read() runs; read() from one thread.
class Imu {
 public:
  virtual ~Imu() = default;

  // Opens/configures the device and starts sampling; every buffer is allocated here.
  [[nodiscard]] virtual IoStatus start() = 0;
  // Stops sampling; read() then returns not_started. Idempotent.
  virtual void stop() = 0;

  // Copies up to out.size() samples, oldest first, t_ns strictly increasing, into out and sets
  // n_out. Waits at most timeout_ns (0 = poll) for the first sample, never for more.
  // Returns ok with n_out >= 1; timeout when nothing arrived; end_of_stream when a finite source
  // is exhausted; not_started before start(); bad_data for an empty span; no_device/io_error on
  // device failure. n_out is 0 whenever the result is not ok. Allocates nothing.
  [[nodiscard]] virtual IoStatus read(std::span<ImuSample> out, std::size_t& n_out,
                                      std::int64_t timeout_ns) = 0;

  // A snapshot of the counters; may be called from any thread.
  [[nodiscard]] virtual ImuStats stats() const = 0;
};

}  // namespace vio::hal
