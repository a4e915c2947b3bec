#pragma once
// SystemdWatchdog: the keep-alive half of systemd's Type=notify contract, decided by the pipeline's
// liveness rather than by the health thread's own. systemd kills and (Restart=on-failure) restarts a
// service that sends no "WATCHDOG=1" within WatchdogSec; sd_watchdog_enabled(3) recommends pinging
// at half that interval. A ping goes out only when every real-time thread made progress (its loop
// counter moved) since the previous check, or has left its loop; a hung thread therefore stops the
// pings and systemd restarts the service, while a hung health thread stops them by itself.
//
// Non-real-time: runs on the health (main) thread.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "vio/firmware/sd_notify.hpp"
#include "vio/firmware/sensor_pipeline.hpp"

namespace vio::firmware {

class SystemdWatchdog {
 public:
  enum class Tick { not_due, pinged, withheld, send_failed };

  // watchdog_usec: $WATCHDOG_USEC (SdNotify::watchdog_usec_from_environment()); 0 = no pings.
  SystemdWatchdog(const SdNotify& notify, std::int64_t watchdog_usec);

  bool enabled() const noexcept { return period_ns_ > 0 && notify_.enabled(); }
  std::int64_t period_ns() const noexcept { return period_ns_; }

  // Call often (every few ms). Once per period it compares `threads` with the previous check: all
  // progressed or exited -> "WATCHDOG=1" (plus "STATUS=<status>" when status is not empty);
  // otherwise no ping and "STATUS=stalled: <names>" instead. The first call only takes the baseline.
  Tick tick(std::int64_t now_mono_ns, const std::vector<ThreadProgress>& threads, std::string_view status);

  std::uint64_t pings() const noexcept { return pings_; }
  std::uint64_t withheld() const noexcept { return withheld_; }
  const std::string& stalled() const noexcept { return stalled_; }  // names at the last withheld ping
  const std::string& last_error() const noexcept { return last_error_; }

 private:
  const SdNotify& notify_;
  std::int64_t period_ns_;
  std::int64_t next_due_ns_ = 0;
  bool have_baseline_ = false;
  std::vector<ThreadProgress> last_;
  std::uint64_t pings_ = 0;
  std::uint64_t withheld_ = 0;
  std::string stalled_;
  std::string last_error_;
};

}  // namespace vio::firmware
