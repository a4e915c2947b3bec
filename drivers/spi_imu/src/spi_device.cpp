#include "vio/drivers/spi_imu/spi_device.hpp"

#include <fcntl.h>
#include <linux/spi/spidev.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace vio::drivers {

namespace {

std::string errno_text(int err) {
  const char* name = strerrordesc_np(err);
  const char* abbrev = strerrorname_np(err);
  return std::string(abbrev != nullptr ? abbrev : "errno " + std::to_string(err)) + ": " +
         (name != nullptr ? name : "unknown error");
}

}  // namespace

hal::IoStatus spidev_status_from_errno(int err) noexcept {
  switch (err) {
    case ENODEV:
    case ENXIO:
    case ESHUTDOWN:
    case EBADF:
      return hal::IoStatus::no_device;
    default:
      return hal::IoStatus::io_error;
  }
}

SpidevDevice::SpidevDevice(SpidevConfig config) : config_(std::move(config)) {
  if (config_.mode > 3 || config_.speed_hz == 0 || config_.bits_per_word == 0) {
    throw std::invalid_argument("spidev " + config_.path +
                                ": needs mode 0..3, speed_hz > 0 and bits_per_word > 0");
  }
  fd_ = ::open(config_.path.c_str(), O_RDWR | O_CLOEXEC);
  if (fd_ < 0) {
    throw std::runtime_error("spidev " + config_.path + ": open failed (" + errno_text(errno) + ")");
  }
  auto refuse = [&](const std::string& what) {
    const int err = errno;
    ::close(fd_);
    fd_ = -1;
    throw std::runtime_error("spidev " + config_.path + ": " + what + " refused (" + errno_text(err) + ")");
  };
  std::uint8_t mode = config_.mode;
  if (::ioctl(fd_, SPI_IOC_WR_MODE, &mode) < 0) refuse("SPI_IOC_WR_MODE " + std::to_string(mode));
  std::uint8_t bits = config_.bits_per_word;
  if (::ioctl(fd_, SPI_IOC_WR_BITS_PER_WORD, &bits) < 0) refuse("SPI_IOC_WR_BITS_PER_WORD " + std::to_string(bits));
  std::uint32_t speed = config_.speed_hz;
  if (::ioctl(fd_, SPI_IOC_WR_MAX_SPEED_HZ, &speed) < 0) refuse("SPI_IOC_WR_MAX_SPEED_HZ " + std::to_string(speed));
}

SpidevDevice::~SpidevDevice() {
  if (fd_ >= 0) ::close(fd_);
}

hal::IoStatus SpidevDevice::transfer(std::span<const std::uint8_t> tx, std::span<std::uint8_t> rx) noexcept {
  if (tx.size() != rx.size() || tx.empty()) return hal::IoStatus::bad_data;
  spi_ioc_transfer xfer{};
  xfer.tx_buf = reinterpret_cast<std::uintptr_t>(tx.data());
  xfer.rx_buf = reinterpret_cast<std::uintptr_t>(rx.data());
  xfer.len = static_cast<std::uint32_t>(tx.size());
  xfer.speed_hz = config_.speed_hz;
  xfer.bits_per_word = config_.bits_per_word;
  // SPI_IOC_MESSAGE(1) returns the number of bytes transferred.
  const int rc = ::ioctl(fd_, SPI_IOC_MESSAGE(1), &xfer);
  if (rc < 0) {
    last_errno_ = errno;
    return spidev_status_from_errno(last_errno_);
  }
  if (static_cast<std::size_t>(rc) != tx.size()) {
    last_errno_ = EIO;
    return hal::IoStatus::io_error;
  }
  return hal::IoStatus::ok;
}

hal::IoStatus SpiDevice::transfer_frames(std::span<const std::uint8_t> tx, std::span<std::uint8_t> rx,
                                         std::size_t frame_bytes, std::uint32_t /*stall_us*/) noexcept {
  if (tx.size() != rx.size() || frame_bytes == 0 || tx.empty() || tx.size() % frame_bytes != 0 ||
      tx.size() / frame_bytes > kMaxFrames) {
    return hal::IoStatus::bad_data;
  }
  for (std::size_t off = 0; off < tx.size(); off += frame_bytes) {
    if (const hal::IoStatus st = transfer(tx.subspan(off, frame_bytes), rx.subspan(off, frame_bytes));
        st != hal::IoStatus::ok) {
      return st;
    }
  }
  return hal::IoStatus::ok;
}

hal::IoStatus SpidevDevice::transfer_frames(std::span<const std::uint8_t> tx, std::span<std::uint8_t> rx,
                                            std::size_t frame_bytes, std::uint32_t stall_us) noexcept {
  if (tx.size() != rx.size() || frame_bytes == 0 || tx.empty() || tx.size() % frame_bytes != 0 ||
      tx.size() / frame_bytes > kMaxFrames || stall_us > 0xFFFF) {
    return hal::IoStatus::bad_data;
  }
  const std::size_t n = tx.size() / frame_bytes;
  std::array<spi_ioc_transfer, kMaxFrames> xfers{};
  for (std::size_t k = 0; k < n; ++k) {
    spi_ioc_transfer& x = xfers[k];
    x.tx_buf = reinterpret_cast<std::uintptr_t>(tx.data() + k * frame_bytes);
    x.rx_buf = reinterpret_cast<std::uintptr_t>(rx.data() + k * frame_bytes);
    x.len = static_cast<std::uint32_t>(frame_bytes);
    x.speed_hz = config_.speed_hz;
    x.bits_per_word = config_.bits_per_word;
    if (k + 1 < n) {
      // Documentation/spi/spidev.rst: cs_change deselects the chip after this transfer;
      // delay_usecs waits after it (the SPI core adds its own CS-high delay, 10 us by default).
      x.cs_change = 1;
      x.delay_usecs = static_cast<std::uint16_t>(stall_us);
    }
  }
  // SPI_IOC_MESSAGE(n) spelled with _IOC: the macro's char[SPI_MSGSIZE(n)] is a variable-length
  // array type for a run-time n, which ISO C++ forbids.
  const unsigned long request = _IOC(_IOC_WRITE, SPI_IOC_MAGIC, 0, SPI_MSGSIZE(n));
  const int rc = ::ioctl(fd_, request, xfers.data());
  if (rc < 0) {
    last_errno_ = errno;
    return spidev_status_from_errno(last_errno_);
  }
  if (static_cast<std::size_t>(rc) != tx.size()) {
    last_errno_ = EIO;
    return hal::IoStatus::io_error;
  }
  return hal::IoStatus::ok;
}

}  // namespace vio::drivers
