#pragma once
// GpiodOutput: hal::GpioOutput on one line through libgpiod 1.6 (gpiod_line_request_output,
// gpiod_line_set_value): the camera trigger. set() records the CLOCK_MONOTONIC time read right
// after the GPIOHANDLE_SET_LINE_VALUES_IOCTL returned, i.e. after the chip driver changed the
// pin (on a memory-mapped SoC GPIO the pin has switched by then; on an I2C/USB expander the
// ioctl returns after the bus transfer). The time before the call is kept too, so the uncertainty
// of the trigger instant is known (last_write_duration_ns).
//
// Threads: set() from one thread; stats() from any. set() allocates nothing.
#include <atomic>
#include <cstdint>
#include <string>

#include "vio/hal/gpio_edges.hpp"

struct gpiod_chip;
struct gpiod_line;

namespace vio::drivers {

struct GpiodOutputConfig {
  std::string chip;          // as GpiodEdgesConfig::chip: name, /dev path or label
  std::uint32_t line = 0;
  bool initial_level = false;
  bool active_low = false;
  bool open_drain = false;
  std::string consumer = "vio-trigger";
};

struct GpiodOutputStats {
  std::uint64_t writes = 0;
  std::uint64_t write_errors = 0;
  std::int64_t last_write_duration_ns = 0;  // ioctl duration of the last set(): the trigger
                                            // instant lies in [t_ns_out - this, t_ns_out]
  std::int64_t max_write_duration_ns = 0;
};

class GpiodOutput final : public hal::GpioOutput {
 public:
  // Throws like GpiodEdges (std::invalid_argument, std::runtime_error naming chip and line).
  explicit GpiodOutput(GpiodOutputConfig config);
  ~GpiodOutput() override;
  GpiodOutput(const GpiodOutput&) = delete;
  GpiodOutput& operator=(const GpiodOutput&) = delete;

  // ok; no_device when the chip went away; io_error for another failed write.
  [[nodiscard]] hal::IoStatus set(bool level, std::int64_t* t_ns_out) override;
  [[nodiscard]] GpiodOutputStats stats() const;
  [[nodiscard]] const std::string& chip_name() const noexcept { return chip_name_; }

 private:
  GpiodOutputConfig config_;
  gpiod_chip* chip_ = nullptr;
  gpiod_line* line_ = nullptr;
  std::string chip_name_;
  std::atomic<std::uint64_t> writes_{0}, write_errors_{0};
  std::atomic<std::int64_t> last_write_ns_{0}, max_write_ns_{0};
};

}  // namespace vio::drivers
