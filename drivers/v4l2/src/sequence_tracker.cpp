#include "vio/drivers/v4l2/sequence_tracker.hpp"

namespace vio::drivers {

std::uint32_t SequenceTracker::next(std::uint32_t device_sequence) noexcept {
  std::uint32_t dropped = 0;
  if (!any_) {
    seq64_ = device_sequence;  // the first frame keeps the device's number
  } else if (!has_last_) {
    seq64_ += 1;  // first frame of a new stream: continue the count, no gap known
  } else {
    // Unsigned subtraction is the difference mod 2^32 (wrap-around). A repeated or backwards
    // number (0 or a huge step) is a driver fault: take it as the next frame, not as 4e9 drops.
    const std::uint32_t step = device_sequence - last_;
    if (step >= 1U && step < 0x80000000U) {
      dropped = step - 1U;
      seq64_ += step;
    } else {
      seq64_ += 1;
    }
  }
  last_ = device_sequence;
  has_last_ = true;
  any_ = true;
  return dropped;
}

}  // namespace vio::drivers
