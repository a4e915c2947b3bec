#pragma once
// Adis16448: hal::Imu for the Analog Devices ADIS16448 on SPI (EuRoC's IMU), in the manner of
// Icm42688 and PX4's ADIS16448 driver: software reset, PROD_ID check, the internal self-test,
// configuration from a register table written and read back, one register re-checked every few
// reads (a wrong one rewritten and counted), burst reads.
//
// The chip has no FIFO and no sample counter: its output registers hold the newest sample,
// updated at 819.2 / 2^D Hz, and DIO1 pulses (data ready) at each update. So:
//  - With a data-ready line (DIO1 on a GPIO, read as GpiodEdges) read() waits for the edge, then
//    reads one burst. The edge's kernel time stamp (CLOCK_MONOTONIC) marks the sample. Edges
//    still queued when the reader wakes mean it came late and the registers were overwritten:
//    an overrun, and the burst holds the newest sample. An edge stamped before the burst began
//    is the sample read; one stamped after is kept for the next read.
//  - Samples are numbered on the chip's sample grid: k advances by the edge interval in
//    periods (so a missed edge or an overrun shows as a seq gap and in `dropped`), and
//    DeviceClockModel (lower envelope) fits host = k * T + offset + drift: the t_ns of a sample
//    is that line, not the edge's own stamp, so interrupt-latency jitter is filtered out, and
//    drift_ppm is the chip's sample clock against CLOCK_MONOTONIC.
//  - Without a data-ready line read() polls a burst every 1/6..1/3 period (dithered); a frame equal to the
//    previous one is the same sample (counted as a duplicate), the host time before a new one is
//    the observation. Coarser: a sample's stamp is only bounded by the poll interval until the
//    model's envelope has seen reads just after updates.
//
// Frames: all-0 or all-1 words (nothing answers), a CRC mismatch (ADIS16448BMLZ, MSC_CTRL bit 4:
// a torn read or noise) or, without the CRC, DIAG_STAT's SPI error flag are rejected and
// counted; a rejected frame makes the next read re-check the configuration (a brown-out that
// switched the CRC off looks like CRC errors).
//
// Errors: a failed transfer returns io_error/no_device and is counted; after
// max_consecutive_errors in a row the next read() resets and reconfigures the chip (at most once
// per reinit_backoff_ns) and streaming resumes on a new time baseline (seq continuing).
//
// Threads as hal::Imu; stats() from any thread. read() allocates nothing.
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>

#include "vio/drivers/device_clock/device_clock_model.hpp"
#include "vio/drivers/gpiod/gpiod_edges.hpp"
#include "vio/drivers/spi_imu/adis16448_burst.hpp"
#include "vio/drivers/spi_imu/adis16448_config.hpp"
#include "vio/drivers/spi_imu/adis16448_registers.hpp"
#include "vio/drivers/spi_imu/imu_rest_check.hpp"
#include "vio/drivers/spi_imu/spi_device.hpp"
#include "vio/hal/clock.hpp"
#include "vio/hal/gpio_edges.hpp"
#include "vio/hal/imu.hpp"

namespace vio::drivers {

enum class Adis16448SelfTest : std::uint8_t { not_run, passed, failed };

struct Adis16448Stats {
  hal::ImuStats hal;                  // samples, dropped (seq gaps), read_errors, rejected (bad frames)
  std::uint64_t overruns = 0;         // reads that found more than one data-ready edge (samples overwritten)
  std::uint64_t bad_crc = 0;
  std::uint64_t all_zero_frames = 0;
  std::uint64_t all_one_frames = 0;
  std::uint64_t spi_error_frames = 0;  // without the CRC: DIAG_STAT bit 3 set
  std::uint64_t diag_overrange = 0;    // accepted frames with DIAG_STAT bit 4 (a sensor over range)
  std::uint64_t duplicates = 0;        // polling: the same sample read again
  std::uint64_t non_increasing = 0;    // stamps not after the previous one (rejected)
  std::uint64_t empty_waits = 0;       // polling: reads that timed out on duplicates only
  std::uint64_t config_checks = 0;
  std::uint64_t config_rewrites = 0;
  std::uint64_t resets = 0;            // software resets + configurations (start and recoveries)
  std::uint64_t reinits = 0;           // recoveries after errors or a changed configuration
  std::uint64_t edges = 0;             // data-ready edges consumed
  std::uint64_t clock_observations = 0;
  std::uint64_t clock_resets = 0;
  bool drift_valid = false;
  double drift_ppm = 0.0;              // sample clock vs CLOCK_MONOTONIC (+: the chip's clock slow)
  Adis16448SelfTest self_test = Adis16448SelfTest::not_run;
  std::uint16_t self_test_diag = 0;    // DIAG_STAT after the self-test (mag/baro failures are not fatal)
  RestCheckReport rest;
};

class Adis16448 final : public hal::Imu {
 public:
  // spi: the bus (SpidevDevice on the target: mode 3, <= 1 MHz). data_ready: DIO1's line, rising
  // edges (nullptr: poll). clock: nullptr for CLOCK_MONOTONIC. Throws std::invalid_argument for a
  // bad config (validate()) or a null spi.
  Adis16448(Adis16448Config config, std::unique_ptr<SpiDevice> spi,
            std::unique_ptr<hal::GpioEdges> data_ready = nullptr, hal::Clock* clock = nullptr);
  ~Adis16448() override;
  Adis16448(const Adis16448&) = delete;
  Adis16448& operator=(const Adis16448&) = delete;

  // Reset, PROD_ID, self-test, configuration written and read back. ok; no_device (PROD_ID
  // wrong: no chip or another chip), io_error (a transfer failed, the self-test failed or a
  // register did not read back); last_error() then says what, naming the device.
  [[nodiscard]] hal::IoStatus start() override;
  void stop() override;
  [[nodiscard]] hal::IoStatus read(std::span<hal::ImuSample> out, std::size_t& n_out,
                                   std::int64_t timeout_ns) override;
  [[nodiscard]] hal::ImuStats stats() const override;
  [[nodiscard]] Adis16448Stats detailed_stats() const;

  // The last start-up/recovery error, e.g. "ADIS16448 on /dev/spidev0.0: PROD_ID (0x56) read
  // 0x4068, expected 0x4040 (16448) (another chip on this chip select?)"; empty when none.
  [[nodiscard]] const char* last_error() const noexcept { return error_.data(); }
  [[nodiscard]] const Adis16448RegisterTable& register_table() const noexcept { return table_; }
  [[nodiscard]] std::int64_t period_ns() const noexcept { return period_ns_; }
  // The newest accepted frame (magnetometer and barometer included), for diagnostics.
  [[nodiscard]] const Adis16448RawFrame& last_frame() const noexcept { return last_frame_; }

 private:
  class MonotonicClock final : public hal::Clock {
   public:
    [[nodiscard]] std::int64_t now_ns() const override;
    void sleep_until_ns(std::int64_t t_ns) override;
  };

  hal::IoStatus configure() noexcept;
  hal::IoStatus self_test() noexcept;
  // Reads registers (pipelined 16-bit frames); values into vals.
  hal::IoStatus read_regs(std::span<const std::uint8_t> regs, std::span<std::uint16_t> vals) noexcept;
  hal::IoStatus read_reg(std::uint8_t reg, std::uint16_t& val) noexcept;
  hal::IoStatus write_reg(std::uint8_t reg, std::uint16_t value) noexcept;  // both bytes, low first
  hal::IoStatus write_byte(std::uint8_t addr, std::uint8_t value) noexcept;
  hal::IoStatus burst() noexcept;
  hal::IoStatus check_next_register() noexcept;
  hal::IoStatus fail(hal::IoStatus st) noexcept;
  void new_baseline() noexcept;
  void drain_edges() noexcept;
  // One frame at host reference time t_ref_ns (edge or read time): numbered, checked, stamped.
  // Returns true when a sample was written to out.
  bool take_frame(hal::ImuSample& out, std::int64_t t_ref_ns) noexcept;
  void set_error(const char* fmt, ...) noexcept __attribute__((format(printf, 2, 3)));

  Adis16448Config config_;
  std::unique_ptr<SpiDevice> spi_;
  std::unique_ptr<hal::GpioEdges> data_ready_;
  MonotonicClock monotonic_;
  hal::Clock& clock_;
  Adis16448RegisterTable table_;
  std::int64_t period_ns_;
  double gyro_scale_, accel_scale_;
  std::size_t burst_bytes_;

  std::array<std::uint8_t, 2 * SpiDevice::kMaxFrames> tx_{}, rx_{};
  std::array<std::uint8_t, adis16448::kBurstBytesMax> btx_{}, brx_{};
  std::array<char, 200> error_{};
  bool running_ = false;
  bool need_reinit_ = false;
  bool check_now_ = false;
  std::int64_t next_reinit_ns_ = 0;
  std::uint32_t consecutive_errors_ = 0;
  std::uint32_t reads_since_check_ = 0;
  std::size_t check_index_ = 0;

  // Stream state.
  bool have_ref_ = false;          // a sample of this baseline has been numbered
  std::int64_t last_ref_ns_ = 0;   // its host reference time
  std::int64_t k_ = 0;             // its index on the chip's sample grid (baseline-relative)
  std::uint64_t seq_base_ = 0;     // seq of k = 0
  std::uint64_t next_seq_ = 0;
  bool have_t_ = false;
  std::int64_t last_t_ns_ = 0;
  bool have_pending_edge_ = false;  // an edge seen after a burst began: the next sample's
  hal::GpioEdge pending_edge_{};
  std::int64_t next_poll_ns_ = 0;   // polling: the next burst's time
  double poll_dither_ = 0.0;        // polling: fraction of the dithered part of the interval
  bool have_prev_frame_ = false;    // polling: duplicate detection
  std::array<std::uint8_t, adis16448::kBurstBytesMax> prev_frame_{};
  Adis16448RawFrame last_frame_{};
  DeviceClockModel model_;
  ImuRestCheck rest_;

  using Counter = std::atomic<std::uint64_t>;
  Counter samples_{0}, dropped_{0}, read_errors_{0}, rejected_{0}, overruns_{0}, bad_crc_{0}, all_zero_{0},
      all_one_{0}, spi_error_frames_{0}, diag_overrange_{0}, duplicates_{0}, non_increasing_{0}, empty_waits_{0},
      config_checks_{0}, config_rewrites_{0}, resets_{0}, reinits_{0}, edges_{0}, clock_observations_{0},
      clock_resets_{0};
  std::atomic<bool> drift_valid_{false};
  std::atomic<double> drift_ppm_{0.0};
  std::atomic<std::uint8_t> self_test_result_{0};
  std::atomic<std::uint16_t> self_test_diag_{0};
  std::atomic<std::uint8_t> rest_result_{0};
  std::atomic<double> rest_accel_{0.0}, rest_gyro_{0.0};
  std::atomic<std::uint32_t> rest_samples_{0};
};

// The board's wiring: the spidev node (mode 3, at most 1 MHz: the burst limit) and, optionally,
// DIO1 as the data-ready line.
struct Adis16448DeviceConfig {
  SpidevConfig spi{"/dev/spidev0.0", 3, adis16448::kMaxBurstSclkHz, 8};
  std::optional<GpiodEdgesConfig> data_ready;  // lines = {DIO1's offset}; rising edges are used
  Adis16448Config imu;
};

// Checks the SPI settings (mode 3, speed <= 1 MHz, 8-bit words: std::invalid_argument naming the
// field), opens spidev (and the GPIO line) and builds the driver; throws std::runtime_error
// naming the node or line.
[[nodiscard]] std::unique_ptr<Adis16448> open_adis16448(const Adis16448DeviceConfig& config);

}  // namespace vio::drivers
