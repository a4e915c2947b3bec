#pragma once
// What V4l2Camera does with each errno the capture ioctls return (V4L2 spec, "ioctl VIDIOC_QBUF,
// VIDIOC_DQBUF" and "Generic Error Codes"):
//  - EAGAIN: a non-blocking DQBUF found no filled buffer: wait (poll) and try again;
//  - EINTR: interrupted by a signal: retry at once;
//  - ENODEV / ENXIO: the device is gone (USB unplug: the node stays until the last close but
//    every ioctl fails): close and reopen with back-off, the caller sees no_device;
//  - EIO: "internal error ... can also indicate temporary problems like signal loss ... the driver
//    might dequeue an (empty) buffer despite returning an error, or even stop capturing": the
//    stream cannot be trusted, close and reopen, io_error;
//  - EPIPE: the last buffer was dequeued (the stream ended); EINVAL: the queue is no longer
//    streaming (a driver error path stopped it) or the state got out of sync: reopen, io_error;
//  - anything else: reopen, io_error.
#include <cstdint>

#include "vio/hal/status.hpp"

namespace vio::drivers {

enum class V4l2ErrorAction : std::uint8_t {
  retry,   // try the same call again now
  wait,    // nothing ready: poll, then try again
  reopen,  // the stream is broken: close the device and reopen it (with back-off)
};

struct V4l2ErrorClass {
  hal::IoStatus status = hal::IoStatus::io_error;  // what acquire() reports
  V4l2ErrorAction action = V4l2ErrorAction::reopen;
};

// For errno e (positive) from DQBUF, QBUF or poll during streaming.
[[nodiscard]] V4l2ErrorClass classify_stream_errno(int e) noexcept;
// For errno e from opening or configuring the device (open, QUERYCAP, S_FMT, REQBUFS, mmap,
// STREAMON): ENOENT/ENODEV/ENXIO no_device (absent), everything else io_error.
[[nodiscard]] hal::IoStatus status_of_setup_errno(int e) noexcept;
// "ENODEV", "EIO", ...; "errno N" for unknown values. Static strings, no allocation.
[[nodiscard]] const char* errno_name(int e) noexcept;

}  // namespace vio::drivers
