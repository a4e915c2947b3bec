#pragma once
// Monotonic time in integer nanoseconds, absolute sleeps, and conversions.
//
// All timestamps in the firmware are int64_t nanoseconds of CLOCK_MONOTONIC (never wall time: it
// does not jump with NTP or settimeofday). int64_t nanoseconds cover +-292 years.
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <ctime>

namespace vio::rt {

inline constexpr std::int64_t kNsPerUs = 1'000;
inline constexpr std::int64_t kNsPerMs = 1'000'000;
inline constexpr std::int64_t kNsPerS = 1'000'000'000;

constexpr std::int64_t ns_from_timespec(const timespec& ts) noexcept {
  return static_cast<std::int64_t>(ts.tv_sec) * kNsPerS + static_cast<std::int64_t>(ts.tv_nsec);
}

// Floors towards minus infinity so tv_nsec is always in [0, 1e9), as POSIX requires.
constexpr timespec timespec_from_ns(std::int64_t t_ns) noexcept {
  std::int64_t sec = t_ns / kNsPerS;
  std::int64_t nsec = t_ns % kNsPerS;
  if (nsec < 0) {
    nsec += kNsPerS;
    sec -= 1;
  }
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(sec);
  ts.tv_nsec = static_cast<long>(nsec);
  return ts;
}

// Seconds (double) to nanoseconds, rounded to nearest.
inline std::int64_t ns_from_s(double s) noexcept { return static_cast<std::int64_t>(std::llround(s * 1e9)); }
constexpr double s_from_ns(std::int64_t ns) noexcept { return static_cast<double>(ns) * 1e-9; }
constexpr std::int64_t ns_from_us(std::int64_t us) noexcept { return us * kNsPerUs; }
constexpr std::int64_t ns_from_ms(std::int64_t ms) noexcept { return ms * kNsPerMs; }
constexpr double us_from_ns(std::int64_t ns) noexcept { return static_cast<double>(ns) * 1e-3; }
constexpr double ms_from_ns(std::int64_t ns) noexcept { return static_cast<double>(ns) * 1e-6; }

// CLOCK_MONOTONIC now, in ns. A vDSO call (no syscall) on Linux x86-64 and AArch64.
inline std::int64_t monotonic_now_ns() noexcept {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return ns_from_timespec(ts);
}

// CPU time consumed by the calling thread, in ns (CLOCK_THREAD_CPUTIME_ID).
inline std::int64_t thread_cpu_time_ns() noexcept {
  timespec ts{};
  ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ns_from_timespec(ts);
}

// Sleeps until CLOCK_MONOTONIC reaches t_ns (returns at once if it already has). An absolute
// deadline does not drift the way a chain of relative sleeps does, and a signal (EINTR) simply
// resumes the same deadline. Returns 0, or the error clock_nanosleep reported (EINVAL for a
// negative time).
inline int sleep_until_ns(std::int64_t t_ns) noexcept {
  const timespec deadline = timespec_from_ns(t_ns);
  int rc = 0;
  do {
    rc = ::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &deadline, nullptr);
  } while (rc == EINTR);
  return rc;
}

// Relative sleep expressed as an absolute one.
inline int sleep_for_ns(std::int64_t d_ns) noexcept { return sleep_until_ns(monotonic_now_ns() + d_ns); }

}  // namespace vio::rt
