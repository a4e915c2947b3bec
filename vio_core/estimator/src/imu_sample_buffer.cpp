#include "vio/core/estimator/imu_sample_buffer.hpp"

namespace vio::core {

ImuSampleBuffer::ImuSampleBuffer(std::size_t capacity) : ring_(capacity == 0 ? 1 : capacity) {}

bool ImuSampleBuffer::push(const ImuMeasurement& m) {
  if (size_ > 0 && m.t_ns <= newest().t_ns) return false;
  if (size_ < ring_.size()) {
    ring_[(head_ + size_) % ring_.size()] = m;
    ++size_;
  } else {
    ring_[head_] = m;
    head_ = (head_ + 1) % ring_.size();
  }
  return true;
}

std::size_t ImuSampleBuffer::last_at_or_before(int64_t t_ns) const {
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

bool ImuSampleBuffer::preintegrate(int64_t t0_ns, int64_t t1_ns, const ImuBias& bias, ImuPreintegrator& out) const {
  if (size_ == 0 || newest().t_ns < t1_ns) return false;
  const std::size_t first = last_at_or_before(t0_ns);
  if (first == size_) return false;
  // reset() keeps the preintegrator's last samples only when they precede or straddle t0; they come
  // from this same stream, so re-feeding from the sample at or before t0 continues seamlessly
  // (samples it already has are refused as not newer).
  if (!out.reset(t0_ns, t1_ns, bias)) return false;
  for (std::size_t k = first; k < size_; ++k) {
    const ImuFeedStatus s = out.add(at(k));
    if (s == ImuFeedStatus::kCompleted || s == ImuFeedStatus::kAfterEnd) break;
  }
  return out.complete();
}

}  // namespace vio::core
