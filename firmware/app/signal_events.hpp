#pragma once
// SignalEvents: SIGTERM, SIGINT (clean stop) and SIGUSR1 (write the statistics now) as events of the
// health (main) loop. The constructor blocks the three signals in the calling thread, so every
// thread created afterwards (all real-time threads) inherits the mask and is never interrupted: no
// EINTR inside a driver call or a sleep of a real-time thread, and no asynchronous handler at all.
// The main loop takes them synchronously with sigtimedwait(), which also serves as its sleep.
// Construct it before the first thread is started.
#include <signal.h>

#include <cstdint>

namespace vio::firmware {

class SignalEvents {
 public:
  enum class Event { none, stop, write_stats };

  SignalEvents();
  ~SignalEvents();  // restores the previous mask of this thread (pending signals then act as usual)
  SignalEvents(const SignalEvents&) = delete;
  SignalEvents& operator=(const SignalEvents&) = delete;

  // Waits up to timeout_ns for one of the signals; none on timeout.
  Event wait(std::int64_t timeout_ns) noexcept;
  int last_signal() const noexcept { return last_signal_; }

 private:
  sigset_t wanted_{};
  sigset_t previous_{};
  int last_signal_ = 0;
};

}  // namespace vio::firmware
