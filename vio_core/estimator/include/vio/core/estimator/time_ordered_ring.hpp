#pragma once
// TimeOrderedRing<T>: the recent history of a stamped stream (T has int64_t t_ns), a fixed-capacity
// ring in strictly increasing time whose oldest entries are overwritten, with a binary search by
// time. Allocates in the constructor only. The storage of ImuSampleBuffer and WheelSpeedBuffer.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace vio::core {

template <class T>
class TimeOrderedRing {
 public:
  // capacity >= 1 entries (0 is taken as 1).
  explicit TimeOrderedRing(std::size_t capacity) : ring_(capacity == 0 ? 1 : capacity) {}

  // Refused (false) unless strictly newer than the newest entry.
  bool push(const T& v) {
    if (size_ > 0 && v.t_ns <= newest().t_ns) return false;
    if (size_ < ring_.size()) {
      ring_[(head_ + size_) % ring_.size()] = v;
      ++size_;
    } else {
      ring_[head_] = v;
      head_ = (head_ + 1) % ring_.size();
    }
    return true;
  }
  void clear() { size_ = 0; }
  std::size_t size() const { return size_; }
  std::size_t capacity() const { return ring_.size(); }
  bool empty() const { return size_ == 0; }
  // i = 0 is the oldest; i < size().
  const T& at(std::size_t i) const { return ring_[(head_ + i) % ring_.size()]; }
  const T& oldest() const { return at(0); }
  const T& newest() const { return at(size_ - 1); }

  // Index of the last entry with t <= t_ns; size() when there is none.
  std::size_t last_at_or_before(int64_t t_ns) const {
    if (size_ == 0 || at(0).t_ns > t_ns) return size_;
    std::size_t lo = 0, hi = size_ - 1;  // invariant: at(lo).t <= t_ns
    while (lo < hi) {
      const std::size_t mid = lo + (hi - lo + 1) / 2;
      if (at(mid).t_ns <= t_ns) {
        lo = mid;
      } else {
        hi = mid - 1;
      }
    }
    return lo;
  }

 private:
  std::vector<T> ring_;
  std::size_t head_ = 0;
  std::size_t size_ = 0;
};

}  // namespace vio::core
