#pragma once
// CanCommandQueue: the hand-over of received VIO_Command frames from the CAN receive thread
// (InboundCanReceiver, the one producer) to the publisher thread (PosePublisher, the one consumer).
// The publisher acts on them between pose epochs and sends the VIO_CommandAck itself, so it stays the
// only thread that sends on the bus (hal::CanBus: send() from one thread, receive() from another).
//
// Real-time: a lock-free SPSC ring inside the object; nothing allocates, locks or blocks.
#include <cstddef>
#include <cstdint>

#include "vio/rt/spsc_ring.hpp"

namespace vio::firmware {

struct CanCommand {
  std::int64_t t_ns = 0;     // reception time (the bus's stamp: CLOCK_MONOTONIC live, dataset time in a replay)
  std::uint8_t command = 0;  // enum vio_can_command_code (or any other value: answered unknown_command)
  std::uint8_t token = 0;    // echoed in the ack
  bool malformed = false;    // DLC < 2 or CAN FD: answered VIO_CAN_RESULT_MALFORMED
};

class CanCommandQueue {
 public:
  // Commands come from people and supervisors at human rates; 64 is far more than can queue up
  // between two epochs (5 ms). A full queue drops the command (counted by the receiver; no ack).
  static constexpr std::size_t capacity = 64;

  // Receiver side. False when full.
  bool push(const CanCommand& c) noexcept { return ring_.try_push(c); }
  // Publisher side: the oldest command (nullptr when none), removed by pop().
  const CanCommand* front() noexcept { return ring_.front(); }
  void pop() noexcept { ring_.pop(); }
  bool empty() const noexcept { return ring_.empty(); }

 private:
  rt::SpscRing<CanCommand, capacity> ring_;
};

}  // namespace vio::firmware
