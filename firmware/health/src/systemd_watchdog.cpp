#include "vio/firmware/systemd_watchdog.hpp"

#include <utility>

namespace vio::firmware {

SystemdWatchdog::SystemdWatchdog(const SdNotify& notify, std::int64_t watchdog_usec)
    : notify_(notify), period_ns_(watchdog_usec > 0 ? watchdog_usec * 1000 / 2 : 0) {}

SystemdWatchdog::Tick SystemdWatchdog::tick(std::int64_t now_mono_ns, const std::vector<ThreadProgress>& threads,
                                            std::string_view status) {
  if (!enabled()) return Tick::not_due;
  if (!have_baseline_) {
    have_baseline_ = true;
    last_ = threads;
    next_due_ns_ = now_mono_ns + period_ns_;
    return Tick::not_due;
  }
  if (now_mono_ns < next_due_ns_) return Tick::not_due;
  next_due_ns_ = now_mono_ns + period_ns_;

  std::string stalled;
  for (const ThreadProgress& t : threads) {
    if (t.exited) continue;
    bool moved = true;  // a thread not seen before counts as new, i.e. alive
    for (const ThreadProgress& before : last_) {
      if (before.name == t.name) moved = t.loops != before.loops;
    }
    if (!moved) stalled += (stalled.empty() ? "" : ", ") + t.name;
  }
  last_ = threads;

  std::string message;
  Tick outcome = Tick::pinged;
  if (stalled.empty()) {
    message = "WATCHDOG=1";
    if (!status.empty()) message.append("\nSTATUS=").append(status);
  } else {
    stalled_ = stalled;
    message = "STATUS=stalled: no progress on " + stalled + " (watchdog ping withheld)";
    outcome = Tick::withheld;
  }
  if (std::string err = notify_.send(message); !err.empty()) {
    last_error_ = std::move(err);
    return Tick::send_failed;
  }
  if (outcome == Tick::pinged) {
    ++pings_;
  } else {
    ++withheld_;
  }
  return outcome;
}

}  // namespace vio::firmware
