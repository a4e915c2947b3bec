#include "vio/drivers/v4l2/v4l2_error.hpp"

#include <cerrno>
#include <cstring>

namespace vio::drivers {

V4l2ErrorClass classify_stream_errno(int e) noexcept {
  switch (e) {
    case EAGAIN: return {hal::IoStatus::timeout, V4l2ErrorAction::wait};
    case EINTR: return {hal::IoStatus::ok, V4l2ErrorAction::retry};
    case ENODEV:
    case ENXIO: return {hal::IoStatus::no_device, V4l2ErrorAction::reopen};
    default: return {hal::IoStatus::io_error, V4l2ErrorAction::reopen};  // EIO, EPIPE, EINVAL, ...
  }
}

hal::IoStatus status_of_setup_errno(int e) noexcept {
  return (e == ENOENT || e == ENODEV || e == ENXIO) ? hal::IoStatus::no_device : hal::IoStatus::io_error;
}

const char* errno_name(int e) noexcept {
  const char* n = ::strerrorname_np(e);  // glibc 2.32+: static strings
  return n != nullptr ? n : "unknown errno";
}

}  // namespace vio::drivers
