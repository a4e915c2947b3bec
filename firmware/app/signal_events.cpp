#include "signal_events.hpp"

#include <pthread.h>

#include <ctime>

namespace vio::firmware {

SignalEvents::SignalEvents() {
  sigemptyset(&wanted_);
  sigaddset(&wanted_, SIGTERM);
  sigaddset(&wanted_, SIGINT);
  sigaddset(&wanted_, SIGUSR1);
  pthread_sigmask(SIG_BLOCK, &wanted_, &previous_);
}

SignalEvents::~SignalEvents() { pthread_sigmask(SIG_SETMASK, &previous_, nullptr); }

SignalEvents::Event SignalEvents::wait(std::int64_t timeout_ns) noexcept {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(timeout_ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(timeout_ns % 1'000'000'000);
  const int sig = sigtimedwait(&wanted_, nullptr, &ts);
  if (sig < 0) return Event::none;  // timeout (EAGAIN) or EINTR
  last_signal_ = sig;
  return sig == SIGUSR1 ? Event::write_stats : Event::stop;
}

}  // namespace vio::firmware
