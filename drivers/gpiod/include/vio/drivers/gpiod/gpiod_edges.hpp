#pragma once
// GpiodEdges: hal::GpioEdges on the Linux GPIO character device through libgpiod 1.6 (the API of
// Debian 12 and Raspberry Pi OS bookworm: gpiod_chip_open_by_name, gpiod_line_request_*_events,
// gpiod_line_event_read_multiple). For IMU data-ready, camera strobe and PPS lines.
//
// Timestamps: libgpiod 1.6 speaks the kernel's v1 GPIO uAPI (GPIO_GET_LINEEVENT_IOCTL). Since
// Linux 5.7 the v1 event timestamp is ktime_get_ns(), i.e. CLOCK_MONOTONIC, taken in the hard
// interrupt handler (drivers/gpio/gpiolib-cdev.c, lineevent_irq_handler; 6.1 checked), so t_ns is
// the kernel's stamp unchanged (on a GPIO expander behind I2C/SPI, whose interrupts are nested
// threads, the stamp is taken in the thread instead, later by the bus transfer). Kernels before 5.7 stamped CLOCK_REALTIME: the constructor
// refuses them (uname) rather than deliver timestamps on the wrong clock.
//
// Direction: the v1 uAPI stamps the edge in the hard interrupt handler but, with both edges
// requested, labels it rising or falling by the level its interrupt thread reads later
// (lineevent_irq_thread). Edges closer together than that thread's latency can be labelled with
// the wrong direction; use one edge direction where the label matters (data-ready, strobe).
//
// Order across lines: events are merged by kernel stamp among those already queued. An event is
// queued by its interrupt thread, so an edge on one line can become readable after a newer edge
// on another line; within a line the order is always the kernel's.
//
// Lost events: the v1 uAPI keeps a 16-event FIFO per line and drops new events silently when it
// is full (lineevent_irq_thread: "event FIFO is full - event dropped"); unlike v2 it carries no
// sequence numbers. So loss is inferred: with both edges requested, two edges of the same
// direction in a row on a line mean at least one edge between them was lost, or (see Direction)
// labelled late; it is counted as 1 dropped (a lower bound) and shown as a gap in seq. A read
// that found the FIFO full is counted in fifo_full_reads (events may have been lost after it
// filled). With one edge direction only, fifo_full_reads is the only sign.
//
// Threads: wait() from one thread; stats() from any. Nothing allocates after construction.
#include <poll.h>

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "vio/hal/gpio_edges.hpp"

struct gpiod_chip;
struct gpiod_line;

namespace vio::drivers {

enum class GpioEdgeKind : std::uint8_t { rising, falling, both };
enum class GpioBias : std::uint8_t { as_is, disabled, pull_up, pull_down };

struct GpiodEdgesConfig {
  // "gpiochip0" (gpiod_chip_open_by_name), "/dev/gpiochip0" (by path) or the chip's label
  // ("gpio-sim.0-node0", "pinctrl-bcm2711"; gpiod_chip_open_by_label).
  std::string chip;
  std::vector<std::uint32_t> lines;  // offsets on the chip, 1 to 64, no duplicates
  GpioEdgeKind edges = GpioEdgeKind::both;
  GpioBias bias = GpioBias::as_is;
  bool active_low = false;           // inverts both the level and the edge direction
  std::string consumer = "vio";      // shown by gpioinfo
};

struct GpiodEdgesStats {
  hal::GpioEdgesStats hal;                 // edges, dropped (inferred), read_errors
  std::uint64_t fifo_full_reads = 0;       // reads that found a line's 16-event kernel FIFO full
  std::uint64_t direction_repeats = 0;     // same-direction edges in a row (both-edge lines)
};

class GpiodEdges final : public hal::GpioEdges {
 public:
  // Opens the chip and requests the lines. Throws std::invalid_argument for a bad configuration
  // and std::runtime_error naming the chip and line for what the system refuses, e.g.
  // "GPIO chip 'gpiochip7' not found (ENOENT)", "GPIO gpiochip0 line 3 is busy: held by
  // 'gpioset' (EBUSY)", "GPIO gpiochip0 has 8 lines: no line 9".
  explicit GpiodEdges(GpiodEdgesConfig config);
  ~GpiodEdges() override;
  GpiodEdges(const GpiodEdges&) = delete;
  GpiodEdges& operator=(const GpiodEdges&) = delete;

  // The oldest edge over all lines (events of different lines merged by kernel timestamp).
  // ok, timeout, no_device (the chip went away: gpio-sim removed, USB GPIO unplugged; lasting),
  // io_error.
  [[nodiscard]] hal::IoStatus wait(hal::GpioEdge& out, std::int64_t timeout_ns) override;
  [[nodiscard]] hal::GpioEdgesStats stats() const override;
  [[nodiscard]] GpiodEdgesStats detailed_stats() const;
  // The chip's name ("gpiochip0") and label ("gpio-sim.0-node0").
  [[nodiscard]] const std::string& chip_name() const noexcept { return chip_name_; }
  [[nodiscard]] const std::string& chip_label() const noexcept { return chip_label_; }

 private:
  static constexpr std::size_t kKernelFifo = 16;  // v1 uAPI per-line event FIFO (gpiolib-cdev.c)
  struct Pending {
    std::int64_t t_ns = 0;
    bool rising = false;
  };
  struct Line {
    gpiod_line* line = nullptr;
    std::uint32_t offset = 0;
    int fd = -1;
    std::array<Pending, kKernelFifo> buf{};
    std::size_t head = 0, count = 0;
    bool have_last = false;
    bool last_rising = false;
  };
  using Counter = std::atomic<std::uint64_t>;

  // Reads every line whose buffer is empty and whose fd is readable now; false on a read error
  // (status in err).
  bool refill(hal::IoStatus& err) noexcept;
  hal::IoStatus read_line(Line& l) noexcept;

  GpiodEdgesConfig config_;
  gpiod_chip* chip_ = nullptr;
  std::string chip_name_, chip_label_;
  std::vector<Line> lines_;
  std::vector<pollfd> pfds_;
  std::vector<std::size_t> pfd_line_;  // pfds_[k] belongs to lines_[pfd_line_[k]]
  std::uint64_t next_seq_ = 0;
  bool gone_ = false;

  Counter edges_{0}, dropped_{0}, read_errors_{0}, fifo_full_reads_{0}, direction_repeats_{0};
};

}  // namespace vio::drivers
