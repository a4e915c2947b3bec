#pragma once
// Icm42688: hal::Imu for the TDK InvenSense ICM-42688-P on SPI (DS-000347), in the manner of PX4's
// InvenSense drivers: soft reset, WHO_AM_I check, configuration from a register table written
// and read back, one register re-checked every few reads (a wrong one rewritten and counted),
// FIFO burst reads.
//
// Data path: the chip writes a 16-byte packet (accel, gyro, temperature, 16-bit ODR time stamp in
// us) into its 2 KiB FIFO at the ODR. With a data-ready line (INT1 on a GPIO, read as GpiodEdges)
// read() waits for the edge, then reads FIFO_COUNT and the packets in one burst; without one it
// polls FIFO_COUNT every half period. Time: the chip's time stamps are unwrapped into a device
// clock (us) and mapped onto CLOCK_MONOTONIC by DeviceClockModel (offset + drift, lower envelope):
// each data-ready edge is paired with the packet it announced (edges and packets counted); when
// polling, the newest packet is paired with the host time right after FIFO_COUNT was read, when
// the burst emptied the FIFO (otherwise that packet is older by an unknown backlog). Samples
// are thus spread by the chip's own time stamps, not by the ODR nominal period, and a sample lost
// shows as a gap in seq (seq advances by the time-stamp gap in ODR periods).
//
// FIFO mode stop-on-full: when the reader falls behind, the FIFO keeps its oldest 128 packets
// (640 ms at 200 Hz) contiguous; the driver delivers what fits, flushes the rest, counts an
// overflow and the loss (from the time-stamp gap at the next packet, unwrapped with the host
// clock's prediction, so any number of 65.536 ms wraps).
//
// Errors: a failed transfer returns io_error/no_device and is counted; after
// max_consecutive_errors in a row the next read() resets and reconfigures the chip (at most once
// per reinit_backoff_ns) and streaming resumes on a new time baseline (clock model restarted,
// seq continuing). A configuration found changed (the chip reset itself, a glitch) is rewritten
// the same way.
//
// Self-test: a plausibility check at rest over the first samples (ImuRestCheck), reported in
// the stats, not fatal. Threads as hal::Imu; stats() from any thread. read() allocates nothing.
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "vio/drivers/gpiod/gpiod_edges.hpp"
#include "vio/drivers/device_clock/device_clock_model.hpp"
#include "vio/drivers/spi_imu/icm42688_config.hpp"
#include "vio/drivers/spi_imu/icm42688_registers.hpp"
#include "vio/drivers/spi_imu/imu_rest_check.hpp"
#include "vio/drivers/spi_imu/spi_device.hpp"
#include "vio/hal/clock.hpp"
#include "vio/hal/gpio_edges.hpp"
#include "vio/hal/imu.hpp"

namespace vio::drivers {

struct Icm42688Stats {
  hal::ImuStats hal;                   // samples, dropped (time-stamp gaps), read_errors, rejected
  std::uint64_t fifo_overflows = 0;    // reads that found the FIFO full (samples were lost)
  std::uint64_t fifo_flushes = 0;      // FIFO flushed (overflow, misaligned packet)
  std::uint64_t empty_reads = 0;       // data-ready edge or poll found no whole packet
  std::uint64_t bad_headers = 0;       // packets not of structure 3 (rejected)
  std::uint64_t invalid_samples = 0;   // packets with the -32768 marker (rejected)
  std::uint64_t non_increasing = 0;    // stamps not after the previous one (rejected)
  std::uint64_t config_checks = 0;     // registers re-checked while streaming
  std::uint64_t config_rewrites = 0;   // registers found wrong and rewritten
  std::uint64_t resets = 0;            // soft resets + configurations done (start and recoveries)
  std::uint64_t reinits = 0;           // recoveries after errors or a changed configuration
  std::uint64_t edges = 0;             // data-ready edges consumed
  std::uint64_t clock_observations = 0;
  std::uint64_t clock_resets = 0;      // device clock jumps seen by the clock model
  std::uint64_t slow_count_reads = 0;  // polling: FIFO_COUNT transfers too slow to pair (preempted)
  bool drift_valid = false;
  double drift_ppm = 0.0;              // device clock vs CLOCK_MONOTONIC (+: device slow)
  RestCheckReport rest;                // plausibility at rest (self-test)
};

class Icm42688 final : public hal::Imu {
 public:
  // spi: the bus (SpidevDevice on the target). data_ready: INT1's line, rising edges (nullptr:
  // poll). clock: nullptr for CLOCK_MONOTONIC. Throws std::invalid_argument for a bad config
  // (validate()) or a null spi.
  Icm42688(Icm42688Config config, std::unique_ptr<SpiDevice> spi,
           std::unique_ptr<hal::GpioEdges> data_ready = nullptr, hal::Clock* clock = nullptr);
  ~Icm42688() override;
  Icm42688(const Icm42688&) = delete;
  Icm42688& operator=(const Icm42688&) = delete;

  // Reset, WHO_AM_I, configuration written and read back, FIFO flushed. ok; no_device (WHO_AM_I
  // wrong: no chip or another chip), io_error (a transfer failed or a register did not read
  // back); last_error() then says what, naming the device.
  [[nodiscard]] hal::IoStatus start() override;
  void stop() override;
  [[nodiscard]] hal::IoStatus read(std::span<hal::ImuSample> out, std::size_t& n_out,
                                   std::int64_t timeout_ns) override;
  [[nodiscard]] hal::ImuStats stats() const override;
  [[nodiscard]] Icm42688Stats detailed_stats() const;

  // The last start-up/recovery error, e.g. "ICM-42688 on /dev/spidev0.0: WHO_AM_I (0x75) read
  // 0x68, expected 0x47 (another chip on this chip select?)"; empty when none. Set by start() and
  // by a recovery inside read(): read it from the thread that made the call that failed.
  [[nodiscard]] const char* last_error() const noexcept { return error_.data(); }
  [[nodiscard]] const Icm42688RegisterTable& register_table() const noexcept { return table_; }
  [[nodiscard]] std::int64_t period_us() const noexcept { return period_us_; }

 private:
  class MonotonicClock final : public hal::Clock {
   public:
    [[nodiscard]] std::int64_t now_ns() const override;
    void sleep_until_ns(std::int64_t t_ns) override;
  };
  struct Pending {  // a decoded packet awaiting its stamp
    std::int64_t d_us = 0;
  };
  static constexpr std::size_t kRecent = 16;  // device times kept for pairing edges with packets

  hal::IoStatus configure() noexcept;
  hal::IoStatus read_regs(std::uint8_t bank, std::uint8_t reg, std::size_t n) noexcept;  // data at rx_[1..]
  hal::IoStatus write_reg(std::uint8_t bank, std::uint8_t reg, std::uint8_t value) noexcept;
  hal::IoStatus select_bank(std::uint8_t bank) noexcept;
  hal::IoStatus read_fifo_count(std::size_t& bytes) noexcept;
  hal::IoStatus flush_fifo() noexcept;
  hal::IoStatus check_next_register() noexcept;
  hal::IoStatus fail(hal::IoStatus st) noexcept;  // counts, schedules a reinit
  void new_baseline() noexcept;
  void drain_edges() noexcept;
  // fresh: the burst emptied the FIFO (its newest packet is the chip's newest).
  std::size_t decode_burst(std::span<hal::ImuSample> out, std::size_t n_packets, bool fresh, std::int64_t t_host_ns,
                           std::size_t edges, std::int64_t t_edge_ns) noexcept;
  void set_error(const char* fmt, ...) noexcept __attribute__((format(printf, 2, 3)));

  Icm42688Config config_;
  std::unique_ptr<SpiDevice> spi_;
  std::unique_ptr<hal::GpioEdges> data_ready_;
  MonotonicClock monotonic_;
  hal::Clock& clock_;
  Icm42688RegisterTable table_;
  std::int64_t period_us_;
  double gyro_scale_, accel_scale_;

  std::array<std::uint8_t, 1 + icm42688::kFifoBytes> tx_{}, rx_{};
  std::array<char, 200> error_{};
  int bank_ = -1;  // selected register bank; -1 unknown
  bool running_ = false;
  bool need_reinit_ = false;
  std::int64_t next_reinit_ns_ = 0;
  std::uint32_t consecutive_errors_ = 0;
  std::uint32_t reads_since_check_ = 0;
  std::size_t check_index_ = 0;

  // Stream state.
  bool have_anchor_ = false;
  bool resync_ = false;           // the next packet does not follow the last one (FIFO flushed)
  std::int64_t last_d_us_ = 0;    // unwrapped device time of the last packet
  std::uint64_t next_seq_ = 0;
  bool have_t_ = false;
  std::int64_t last_t_ns_ = 0;
  std::array<std::int64_t, kRecent> recent_d_us_{};
  std::size_t recent_head_ = 0;    // next slot
  std::size_t recent_count_ = 0;
  std::size_t unpaired_ = 0;       // packets read whose data-ready edge has not been seen yet
  DeviceClockModel model_;
  ImuRestCheck rest_;

  using Counter = std::atomic<std::uint64_t>;
  Counter samples_{0}, dropped_{0}, read_errors_{0}, rejected_{0}, fifo_overflows_{0}, fifo_flushes_{0},
      empty_reads_{0}, bad_headers_{0}, invalid_samples_{0}, non_increasing_{0}, config_checks_{0},
      config_rewrites_{0}, resets_{0}, reinits_{0}, edges_{0}, clock_observations_{0}, clock_resets_{0},
      slow_count_reads_{0};
  std::atomic<bool> drift_valid_{false};
  std::atomic<double> drift_ppm_{0.0};
  std::atomic<std::uint8_t> rest_result_{0};
  std::atomic<double> rest_accel_{0.0}, rest_gyro_{0.0};
  std::atomic<std::uint32_t> rest_samples_{0};
};

// The board's wiring: the spidev node and, optionally, the data-ready line.
struct Icm42688DeviceConfig {
  SpidevConfig spi;
  std::optional<GpiodEdgesConfig> data_ready;  // lines = {INT1's offset}; rising edges are used
  Icm42688Config imu;
};

// Opens spidev (and the GPIO line) and builds the driver; throws std::invalid_argument /
// std::runtime_error naming the node or line (SpidevDevice, GpiodEdges).
[[nodiscard]] std::unique_ptr<Icm42688> open_icm42688(const Icm42688DeviceConfig& config);

}  // namespace vio::drivers
