#pragma once
// FakeCanSocketOps: a scripted kernel for SocketCanBus host tests. Time is manual (mono_ns), the
// results of send() and the frames receive() delivers are scripted in fixed arrays, so the fake
// itself allocates nothing and allocation tests measure the driver only.
#include <linux/can.h>

#include <array>
#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "vio/drivers/socketcan/can_socket_ops.hpp"

namespace vio::drivers::test {

class FakeCanSocketOps final : public CanSocketOps {
 public:
  static constexpr std::size_t cap = 4096;
  static constexpr std::int64_t realtime_offset_ns = 1'700'000'000'000'000'000;  // real - mono

  struct Rx {
    canfd_frame frame{};
    std::size_t size = CAN_MTU;
    CanRxMeta meta;
    long error = 0;          // != 0: receive() returns this (-errno) instead of a frame
    std::int64_t at_ns = 0;  // becomes readable at this monotonic time
  };

  // State the test sets.
  std::int64_t mono_ns = 1'000'000'000;
  int index_result = 3;  // interface_index(): > 0 index, < 0 -errno
  CanLinkInfo link{true, true, CAN_MTU};
  CanSocketOpenResult open_result{7, 0, ""};  // fd < 0: open() fails with error/step

  // What the driver did.
  int opens = 0, replaces = 0, closes = 0, probes = 0, last_replace_target = -1;
  CanSocketParams last_params;
  std::array<can_filter, 8> last_filters{};
  std::array<canfd_frame, cap> sent{};
  std::array<std::size_t, cap> sent_size{};
  std::size_t sent_count = 0;
  std::size_t send_calls = 0;

  // Scripted send() results, consumed one per call; past the end every write succeeds.
  void script_send(long result) noexcept { send_script_[send_tail_++ % cap] = result; }
  void script_rx(const Rx& r) noexcept { rx_[rx_tail_++ % cap] = r; }
  static Rx data_frame(std::uint32_t can_id, std::uint8_t len, std::int64_t at_ns,
                       std::int64_t t_real_ns = -1, bool fd = false) noexcept {
    Rx r;
    r.frame.can_id = can_id;
    r.frame.len = len;
    for (std::uint8_t i = 0; i < len; ++i) {
      r.frame.data[i] = static_cast<std::uint8_t>(0xA0U + i);
    }
    r.size = fd ? CANFD_MTU : CAN_MTU;
    r.at_ns = at_ns;
    r.meta.t_realtime_ns = t_real_ns;
    return r;
  }

  int interface_index(const char*) noexcept override {
    ++probes;
    return index_result;
  }
  int link_info(const char*, CanLinkInfo& out) noexcept override {
    out = link;
    return 0;
  }
  CanSocketOpenResult open(const CanSocketParams& p) noexcept override {
    ++opens;
    last_params = p;
    if (p.filters != nullptr) {
      std::memcpy(last_filters.data(), p.filters, std::min(p.filter_count, last_filters.size()) * sizeof(can_filter));
    }
    CanSocketOpenResult r = open_result;
    if (r.fd >= 0) {
      r.fd += opens - 1;  // a new number each time
    }
    return r;
  }
  int replace(int target, int) noexcept override {
    ++replaces;
    last_replace_target = target;
    return 0;
  }
  void close(int) noexcept override { ++closes; }
  ssize_t send(int, const void* frame, std::size_t size) noexcept override {
    ++send_calls;
    if (send_head_ != send_tail_) {
      const long r = send_script_[send_head_++ % cap];
      if (r < 0) {
        return r;
      }
    }
    std::memcpy(&sent[sent_count % cap], frame, size);
    sent_size[sent_count % cap] = size;
    ++sent_count;
    return static_cast<ssize_t>(size);
  }
  ssize_t receive(int, void* frame, std::size_t capacity, CanRxMeta& meta) noexcept override {
    if (rx_head_ == rx_tail_ || rx_[rx_head_ % cap].at_ns > mono_ns) {
      return -EAGAIN;
    }
    const Rx& r = rx_[rx_head_++ % cap];
    if (r.error != 0) {
      return r.error;
    }
    std::memcpy(frame, &r.frame, std::min(capacity, r.size));
    meta = r.meta;
    return static_cast<ssize_t>(r.size);
  }
  int wait_readable(int, std::int64_t timeout_ns) noexcept override {
    if (rx_head_ != rx_tail_ && rx_[rx_head_ % cap].at_ns <= mono_ns + timeout_ns) {
      mono_ns = std::max(mono_ns, rx_[rx_head_ % cap].at_ns);
      return 1;
    }
    mono_ns += timeout_ns;
    return 0;
  }
  void sleep_until_ns(std::int64_t t_ns) noexcept override { mono_ns = std::max(mono_ns, t_ns); }
  std::int64_t monotonic_ns() noexcept override { return mono_ns; }
  std::int64_t realtime_ns() noexcept override { return mono_ns + realtime_offset_ns; }

 private:
  std::array<long, cap> send_script_{};
  std::size_t send_head_ = 0, send_tail_ = 0;
  std::array<Rx, cap> rx_{};
  std::size_t rx_head_ = 0, rx_tail_ = 0;
};

}  // namespace vio::drivers::test
