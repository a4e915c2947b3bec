#include "vio/core/estimator/imu_sample_buffer.hpp"

namespace vio::core {

ImuSampleBuffer::ImuSampleBuffer(std::size_t capacity) : ring_(capacity) {}

bool ImuSampleBuffer::preintegrate(int64_t t0_ns, int64_t t1_ns, const ImuBias& bias, ImuPreintegrator& out) const {
  if (ring_.empty() || newest().t_ns < t1_ns) return false;
  const std::size_t first = ring_.last_at_or_before(t0_ns);
  if (first == ring_.size()) return false;
  // reset() keeps the preintegrator's last samples only when they precede or straddle t0; they come
  // from this same stream, so re-feeding from the sample at or before t0 continues seamlessly
  // (samples it already has are refused as not newer).
  if (!out.reset(t0_ns, t1_ns, bias)) return false;
  for (std::size_t k = first; k < ring_.size(); ++k) {
    const ImuFeedStatus s = out.add(ring_.at(k));
    if (s == ImuFeedStatus::kCompleted || s == ImuFeedStatus::kAfterEnd) break;
  }
  return out.complete();
}

}  // namespace vio::core
