#pragma once
// V4l2DeviceOps: the system calls V4l2Camera makes, behind a thin interface so host tests can
// fake a V4L2 device (this machine's kernel has no V4L2 at all) and drive the unplug, EIO,
// reopen and back-off paths; LinuxV4l2DeviceOps is the real thing. The camera speaks the V4L2
// ioctl ABI itself (VIDIOC_* with the linux/videodev2.h structs), so the seam is ioctl() plus the
// few calls around it, and a fake interprets the same requests the kernel does.
//
// Every call is noexcept, allocates nothing and reports failure as a negative errno.
#include <cstddef>
#include <cstdint>

namespace vio::drivers {

// Bits of wait()'s result.
inline constexpr int kV4l2Readable = 1;  // POLLIN on the device: a filled buffer can be dequeued
inline constexpr int kV4l2Error = 2;     // POLLERR/POLLHUP on the device: DQBUF will say why
inline constexpr int kV4l2Woken = 4;     // the wake-up descriptor was signalled

class V4l2DeviceOps {
 public:
  virtual ~V4l2DeviceOps() = default;

  // open(path, O_RDWR | O_NONBLOCK | O_CLOEXEC): descriptor or -errno.
  virtual int open(const char* path) noexcept = 0;
  virtual void close(int fd) noexcept = 0;
  // ioctl(fd, request, arg): 0 or -errno; EINTR is retried inside.
  virtual int ioctl(int fd, unsigned long request, void* arg) noexcept = 0;
  // mmap(nullptr, length, PROT_READ | PROT_WRITE, MAP_SHARED, fd, offset): the mapping, or nullptr
  // with -errno in *error.
  virtual void* map(int fd, std::size_t length, std::int64_t offset, int* error) noexcept = 0;
  virtual void unmap(void* addr, std::size_t length) noexcept = 0;
  // A wake-up descriptor (eventfd, non-blocking) another thread can signal to end a wait().
  virtual int wake_open() noexcept = 0;
  virtual void wake_signal(int wake_fd) noexcept = 0;
  virtual void wake_drain(int wake_fd) noexcept = 0;
  // poll() on the device and the wake-up descriptor for at most timeout_ns: a mask of kV4l2*
  // bits, 0 on timeout, -errno.
  virtual int wait(int fd, int wake_fd, std::int64_t timeout_ns) noexcept = 0;
  virtual void sleep_until_ns(std::int64_t t_ns) noexcept = 0;  // CLOCK_MONOTONIC
  virtual std::int64_t monotonic_ns() noexcept = 0;
};

class LinuxV4l2DeviceOps final : public V4l2DeviceOps {
 public:
  int open(const char* path) noexcept override;
  void close(int fd) noexcept override;
  int ioctl(int fd, unsigned long request, void* arg) noexcept override;
  void* map(int fd, std::size_t length, std::int64_t offset, int* error) noexcept override;
  void unmap(void* addr, std::size_t length) noexcept override;
  int wake_open() noexcept override;
  void wake_signal(int wake_fd) noexcept override;
  void wake_drain(int wake_fd) noexcept override;
  int wait(int fd, int wake_fd, std::int64_t timeout_ns) noexcept override;
  void sleep_until_ns(std::int64_t t_ns) noexcept override;
  std::int64_t monotonic_ns() noexcept override;

  // A process-wide instance (the class has no state).
  static LinuxV4l2DeviceOps& instance() noexcept;
};

}  // namespace vio::drivers
