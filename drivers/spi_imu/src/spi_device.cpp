#include "vio/drivers/spi_imu/spi_device.hpp"

#include <fcntl.h>
#include <linux/spi/spidev.h>
#include <sys/ioctl.h>
#include <unistd.h>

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

}  // namespace vio::drivers
