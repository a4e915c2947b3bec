#pragma once
// InboundCanReceiver: the CAN receive thread (vio-can-rx). It waits on hal::CanBus::receive() with a
// short timeout (so a stop is prompt), decodes our inbound frames (decode_inbound) and dispatches:
//   VIO_Command    -> CanCommandQueue, to the publisher thread, which acts on it between epochs and
//                     sends the VIO_CommandAck (the publisher stays the only sender on the bus);
//                     malformed ones (DLC < 2) are forwarded too, to be answered `malformed`.
//                     With commands disabled (can.commands: false) they are counted and ignored (no ack).
//   VIO_WheelSpeed -> counted (received, lost by Counter gaps, malformed) and handed to the optional
//                     WheelSpeedObserver as {reception time, speed, yaw rate}; ignored (counted)
//                     when disabled (can.wheel_speed: false).
// Other identifiers are not ours and are only counted.
//
// Real-time: after start() the loop allocates nothing, takes no lock and does no I/O besides the
// bus's receive(). Liveness: progress() counts loops (one per receive, i.e. at least every timeout),
// for the health thread's systemd watchdog.
#include <atomic>
#include <cstdint>
#include <string>

#include "vio/firmware/can_command_queue.hpp"
#include "vio/firmware/can_inbound.hpp"
#include "vio/firmware/sensor_pipeline.hpp"  // ThreadProgress
#include "vio/firmware/wheel_speed_observer.hpp"
#include "vio/hal/can_bus.hpp"
#include "vio/rt/rt_thread.hpp"

namespace vio::firmware {

struct InboundCanReceiverConfig {
  std::uint32_t base_id = 0x300;  // as PoseCanConfig::base_id: VIO_Command is base + 0x20
  bool commands = true;           // can.commands
  bool wheel_speed = true;        // can.wheel_speed
  // How long one receive() waits: the longest a stop request waits, and the loop's liveness period.
  std::int64_t receive_timeout_ns = 20'000'000;
  rt::RtThreadConfig thread;  // placement (cpu, SCHED_FIFO); an empty name becomes "vio-can-rx"
  // Called by the thread with true when it enters its steady-state loop and false when it leaves
  // (tests mark an allocation-guard section with it); null: nothing.
  void (*steady_state_hook)(bool entering) = nullptr;
};

struct InboundCanStats {
  std::uint64_t frames = 0;               // frames received from the bus
  std::uint64_t not_ours = 0;             // other identifiers
  std::uint64_t bus_errors = 0;           // receive() failures (bus-off, interface down)
  std::uint64_t commands_received = 0;    // VIO_Command frames, malformed included
  std::uint64_t commands_malformed = 0;
  std::uint64_t commands_ignored = 0;     // commands disabled: not forwarded, no ack
  std::uint64_t commands_dropped = 0;     // the queue to the publisher was full: no ack
  std::uint64_t wheel_speed_received = 0;  // well-formed VIO_WheelSpeed frames
  std::uint64_t wheel_speed_lost = 0;      // frames missing by the Counter (gaps, mod 256)
  std::uint64_t wheel_speed_malformed = 0;
  std::uint64_t wheel_speed_ignored = 0;   // wheel speed disabled
};

class InboundCanReceiver {
 public:
  // bus, commands and wheel (when not null) must outlive the receiver.
  InboundCanReceiver(hal::CanBus& bus, CanCommandQueue& commands, const InboundCanReceiverConfig& config,
                     WheelSpeedObserver* wheel = nullptr);
  ~InboundCanReceiver();  // stop()
  InboundCanReceiver(const InboundCanReceiver&) = delete;
  InboundCanReceiver& operator=(const InboundCanReceiver&) = delete;

  // Starts the thread. Returns "" or what of its placement was refused (it runs on regardless).
  std::string start();
  // Requests the stop and joins (within one receive timeout).
  void stop();

  // One receive (waiting up to timeout_ns) and its dispatch: the thread's loop body, also for tests
  // that drive the receiver without its thread. Not while the thread runs.
  void poll_once(std::int64_t timeout_ns) noexcept;

  // Any thread.
  InboundCanStats stats() const noexcept;
  ThreadProgress progress() const;  // name "vio-can-rx" (allocates: the health thread's side)
  const rt::RtThreadReport* thread_report() const noexcept { return thread_.joinable() ? &thread_.report() : nullptr; }

 private:
  void run(rt::StopToken stop) noexcept;
  void dispatch(const hal::CanFrame& f) noexcept;

  hal::CanBus& bus_;
  CanCommandQueue& commands_;
  InboundCanReceiverConfig config_;
  WheelSpeedObserver* wheel_;
  rt::RtThread thread_;
  bool have_wheel_counter_ = false;  // receiving thread only
  std::uint8_t last_wheel_counter_ = 0;

  std::atomic<std::uint64_t> loops_{0};
  std::atomic<bool> exited_{false};
  std::atomic<std::uint64_t> frames_{0}, not_ours_{0}, bus_errors_{0}, commands_received_{0}, commands_malformed_{0},
      commands_ignored_{0}, commands_dropped_{0}, wheel_received_{0}, wheel_lost_{0}, wheel_malformed_{0},
      wheel_ignored_{0};
};

}  // namespace vio::firmware
