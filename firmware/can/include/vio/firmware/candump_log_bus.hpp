#pragma once
// CandumpLogBus: a hal::CanBus that puts nothing on a wire and writes every frame sent to it into a
// `candump -l` log (CandumpLogWriter), stamped with the given clock; vio-firmware --can-log uses it
// to record what would go on the bus, and canplayer can put such a log on a real bus later.
//
// send() is real-time safe: it validates the frame and pushes it into a lock-free SPSC ring
// (nothing allocates, locks or does I/O); a writer thread drains the ring into the file. A full ring
// refuses the frame with would_block, like a full controller transmit queue. A failed write (disk
// full) takes the bus `down`: later sends fail with no_device and stats().tx_errors counts them.
// There is no inbound traffic: receive() waits out its timeout and returns timeout.
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <thread>

#include "vio/firmware/candump_log_writer.hpp"
#include "vio/hal/can_bus.hpp"
#include "vio/hal/clock.hpp"

namespace vio::firmware {

class CandumpLogBus final : public hal::CanBus {
 public:
  static constexpr std::size_t ring_capacity = 1024;  // frames; 146 ms of the full 200 Hz load

  // Creates the log (throws like CandumpLogWriter) and starts the writer thread.
  CandumpLogBus(const std::string& path, hal::Clock& clock, std::string_view iface = "vcan0");
  ~CandumpLogBus() override;  // writes what is queued, flushes, closes
  CandumpLogBus(const CandumpLogBus&) = delete;
  CandumpLogBus& operator=(const CandumpLogBus&) = delete;

  [[nodiscard]] hal::IoStatus send(const hal::CanFrame& f) override;
  [[nodiscard]] hal::IoStatus receive(hal::CanFrame& out, std::int64_t timeout_ns) override;
  [[nodiscard]] hal::CanErrorState error_state() const override;
  [[nodiscard]] hal::CanStats stats() const override;

  // Waits until every frame accepted so far is in the file and flushed. From one thread at a time,
  // not a real-time one.
  // False when a write failed.
  bool flush();
  [[nodiscard]] std::uint64_t lines_written() const noexcept { return written_.load(std::memory_order_acquire); }

 private:
  struct Queue;
  void writer_main();

  hal::Clock& clock_;
  CandumpLogWriter writer_;
  std::unique_ptr<Queue> queue_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> down_{false};
  std::atomic<std::uint64_t> flush_target_{0};  // set by flush(): frames it waits for
  std::atomic<std::uint64_t> flushed_{0};       // frames in the file and flushed
  std::atomic<std::uint64_t> accepted_{0};
  std::atomic<std::uint64_t> written_{0};
  std::atomic<std::uint64_t> queue_full_{0};
  std::atomic<std::uint64_t> bad_frames_{0};
  std::atomic<std::uint64_t> tx_errors_{0};
  std::thread thread_;
};

}  // namespace vio::firmware
