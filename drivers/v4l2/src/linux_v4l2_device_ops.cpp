#include <fcntl.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <ctime>

#include "vio/drivers/v4l2/v4l2_device_ops.hpp"
#include "vio/rt/clock.hpp"

namespace vio::drivers {

int LinuxV4l2DeviceOps::open(const char* path) noexcept {
  const int fd = ::open(path, O_RDWR | O_NONBLOCK | O_CLOEXEC);
  return fd >= 0 ? fd : -errno;
}

void LinuxV4l2DeviceOps::close(int fd) noexcept {
  if (fd >= 0) {
    ::close(fd);
  }
}

int LinuxV4l2DeviceOps::ioctl(int fd, unsigned long request, void* arg) noexcept {
  for (;;) {
    if (::ioctl(fd, request, arg) == 0) {
      return 0;
    }
    if (errno != EINTR) {
      return -errno;
    }
  }
}

void* LinuxV4l2DeviceOps::map(int fd, std::size_t length, std::int64_t offset, int* error) noexcept {
  void* p = ::mmap(nullptr, length, PROT_READ | PROT_WRITE, MAP_SHARED, fd, static_cast<off_t>(offset));
  if (p == MAP_FAILED) {
    if (error != nullptr) {
      *error = -errno;
    }
    return nullptr;
  }
  return p;
}

void LinuxV4l2DeviceOps::unmap(void* addr, std::size_t length) noexcept {
  if (addr != nullptr) {
    ::munmap(addr, length);
  }
}

int LinuxV4l2DeviceOps::wake_open() noexcept {
  const int fd = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  return fd >= 0 ? fd : -errno;
}

void LinuxV4l2DeviceOps::wake_signal(int wake_fd) noexcept {
  const std::uint64_t one = 1;
  // A full counter (EAGAIN) already wakes the reader; nothing else can fail on an eventfd.
  (void)!::write(wake_fd, &one, sizeof one);
}

void LinuxV4l2DeviceOps::wake_drain(int wake_fd) noexcept {
  std::uint64_t n = 0;
  (void)!::read(wake_fd, &n, sizeof n);
}

int LinuxV4l2DeviceOps::wait(int fd, int wake_fd, std::int64_t timeout_ns) noexcept {
  pollfd p[2] = {{fd, POLLIN, 0}, {wake_fd, POLLIN, 0}};
  const nfds_t n = wake_fd >= 0 ? 2U : 1U;
  const timespec ts = rt::timespec_from_ns(timeout_ns > 0 ? timeout_ns : 0);
  const int rc = ::ppoll(p, n, &ts, nullptr);
  if (rc < 0) {
    return errno == EINTR ? 0 : -errno;
  }
  int mask = 0;
  if ((p[0].revents & POLLIN) != 0) {
    mask |= kV4l2Readable;
  }
  if ((p[0].revents & (POLLERR | POLLHUP | POLLNVAL)) != 0) {
    mask |= kV4l2Error;
  }
  if (n == 2U && (p[1].revents & POLLIN) != 0) {
    mask |= kV4l2Woken;
  }
  return mask;
}

void LinuxV4l2DeviceOps::sleep_until_ns(std::int64_t t_ns) noexcept { (void)rt::sleep_until_ns(t_ns); }

std::int64_t LinuxV4l2DeviceOps::monotonic_ns() noexcept { return rt::monotonic_now_ns(); }

LinuxV4l2DeviceOps& LinuxV4l2DeviceOps::instance() noexcept {
  static LinuxV4l2DeviceOps ops;
  return ops;
}

}  // namespace vio::drivers
