#pragma once
// SpiDevice: the seam between a register-level SPI driver and the bus. One full-duplex transfer
// with chip select held for its whole length (a register burst: address byte, then data), so a
// host test can put a scripted register file behind it (tests/drivers/spi_imu_fake_device.hpp)
// and the target uses spidev (SpidevDevice).
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "vio/hal/status.hpp"

namespace vio::drivers {

class SpiDevice {
 public:
  virtual ~SpiDevice() = default;
  // Clocks tx.size() bytes out and the same number in (rx.size() == tx.size()). ok, io_error
  // (the controller failed the message), no_device (the device node went away) or bad_data
  // (rx/tx of different sizes). Allocates nothing.
  [[nodiscard]] virtual hal::IoStatus transfer(std::span<const std::uint8_t> tx,
                                               std::span<std::uint8_t> rx) noexcept = 0;
  // Several frames of frame_bytes each in a row, chip select released between frames for at
  // least stall_us (chips with word-wise register access, e.g. the ADIS16448: 16-bit frames
  // with tSTALL between them). tx.size() == rx.size(), a multiple of frame_bytes, at most
  // kMaxFrames frames: otherwise bad_data. The default runs one transfer() per frame, which
  // releases chip select between them but cannot promise the stall time (fakes); SpidevDevice
  // sends them as one message with the gaps. Allocates nothing.
  static constexpr std::size_t kMaxFrames = 16;
  [[nodiscard]] virtual hal::IoStatus transfer_frames(std::span<const std::uint8_t> tx, std::span<std::uint8_t> rx,
                                                      std::size_t frame_bytes, std::uint32_t stall_us) noexcept;
  // For error messages: "/dev/spidev0.0".
  [[nodiscard]] virtual const std::string& name() const noexcept = 0;
};

struct SpidevConfig {
  std::string path = "/dev/spidev0.0";
  std::uint8_t mode = 3;             // SPI_MODE_0..3; the ICM-42688 takes 0 or 3 (DS-000347 9.4), the ADIS16448 3
  std::uint32_t speed_hz = 10'000'000;  // the ICM-42688 allows 24 MHz; 10 MHz leaves margin (ADIS16448: 1 MHz)
  std::uint8_t bits_per_word = 8;
};

// SpidevDevice: SpiDevice on the Linux spidev character device (Documentation/spi/spidev.rst):
// SPI_IOC_WR_MODE/SPI_IOC_WR_MAX_SPEED_HZ/SPI_IOC_WR_BITS_PER_WORD at open, then each transfer()
// is one SPI_IOC_MESSAGE(1) (one spi_ioc_transfer, chip select held throughout).
class SpidevDevice final : public SpiDevice {
 public:
  // Throws std::invalid_argument for a mode > 3, speed 0 or bits_per_word 0, and
  // std::runtime_error naming the node for what the kernel refuses, e.g.
  // "spidev /dev/spidev0.0: open failed (ENOENT: No such file or directory)" or
  // "spidev /dev/spidev0.0: SPI_IOC_WR_MODE 3 refused (EINVAL: ...)".
  explicit SpidevDevice(SpidevConfig config);
  ~SpidevDevice() override;
  SpidevDevice(const SpidevDevice&) = delete;
  SpidevDevice& operator=(const SpidevDevice&) = delete;

  [[nodiscard]] hal::IoStatus transfer(std::span<const std::uint8_t> tx,
                                       std::span<std::uint8_t> rx) noexcept override;
  // One SPI_IOC_MESSAGE(n): each frame a spi_ioc_transfer with cs_change = 1 (chip select
  // released after it) and delay_usecs = stall_us, except the last.
  [[nodiscard]] hal::IoStatus transfer_frames(std::span<const std::uint8_t> tx, std::span<std::uint8_t> rx,
                                              std::size_t frame_bytes, std::uint32_t stall_us) noexcept override;
  [[nodiscard]] const std::string& name() const noexcept override { return config_.path; }
  // errno of the last failed transfer (0 when none failed yet).
  [[nodiscard]] int last_errno() const noexcept { return last_errno_; }

 private:
  SpidevConfig config_;
  int fd_ = -1;
  int last_errno_ = 0;
};

// Maps an errno from a failed transfer ioctl onto hal::IoStatus: the node gone (ENODEV, ENXIO,
// ESHUTDOWN, EBADF after an unbind) is no_device; anything else (EIO, ETIMEDOUT, EMSGSIZE...)
// io_error.
[[nodiscard]] hal::IoStatus spidev_status_from_errno(int err) noexcept;

}  // namespace vio::drivers
