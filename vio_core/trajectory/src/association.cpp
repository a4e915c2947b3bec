#include "vio/core/trajectory/association.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace vio::core {

std::vector<PoseMatch> associate(const Trajectory& gt, const Trajectory& est, const AssociationOptions& options) {
  if (gt.has_timestamps != est.has_timestamps) {
    throw std::invalid_argument(
        "cannot associate a trajectory with timestamps and one without (KITTI): both must be KITTI or neither");
  }
  std::vector<PoseMatch> matches;
  if (!gt.has_timestamps) {
    const std::size_t n = std::min(gt.size(), est.size());
    matches.reserve(n);
    for (std::size_t k = 0; k < n; ++k) {
      matches.push_back({k, k});
    }
    return matches;
  }
  if (!(options.tolerance_s > 0.0) || !(options.tolerance_s <= kMaxToleranceS)) {
    throw std::invalid_argument("association tolerance must be in (0, " + std::to_string(kMaxToleranceS) + "] s");
  }
  if (!(std::abs(options.offset_s) <= kMaxOffsetS)) {
    throw std::invalid_argument("association offset must be within +-" + std::to_string(kMaxOffsetS) + " s");
  }
  const auto tolerance_ns = static_cast<int64_t>(std::llround(options.tolerance_s * 1e9));
  const auto offset_ns = static_cast<int64_t>(std::llround(options.offset_s * 1e9));

  struct Candidate {
    int64_t diff_ns;
    std::size_t gt;
    std::size_t est;
  };
  std::vector<Candidate> candidates;
  // Both stamp lists are sorted (the reader guarantees it), so the gt window of each estimate is found
  // by binary search; all candidates within the tolerance are collected (strict '<' as associate.py).
  for (std::size_t e = 0; e < est.size(); ++e) {
    const int64_t t = est.poses[e].t_ns + offset_ns;
    auto it = std::lower_bound(gt.poses.begin(), gt.poses.end(), t - tolerance_ns,
                               [](const StampedPose& p, int64_t v) { return p.t_ns < v; });
    for (; it != gt.poses.end() && it->t_ns < t + tolerance_ns + 1; ++it) {
      const int64_t diff = it->t_ns > t ? it->t_ns - t : t - it->t_ns;
      if (diff < tolerance_ns) {
        candidates.push_back({diff, static_cast<std::size_t>(it - gt.poses.begin()), e});
      }
    }
  }
  std::sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) {
    if (a.diff_ns != b.diff_ns) return a.diff_ns < b.diff_ns;
    if (a.gt != b.gt) return a.gt < b.gt;
    return a.est < b.est;
  });
  std::vector<bool> gt_used(gt.size(), false);
  std::vector<bool> est_used(est.size(), false);
  for (const Candidate& c : candidates) {
    if (!gt_used[c.gt] && !est_used[c.est]) {
      gt_used[c.gt] = true;
      est_used[c.est] = true;
      matches.push_back({c.gt, c.est});
    }
  }
  std::sort(matches.begin(), matches.end(), [](const PoseMatch& a, const PoseMatch& b) { return a.est_index < b.est_index; });
  return matches;
}

MatchedTrajectories select_matches(const Trajectory& gt, const Trajectory& est, const std::vector<PoseMatch>& matches) {
  MatchedTrajectories m;
  m.gt.has_timestamps = gt.has_timestamps;
  m.est.has_timestamps = est.has_timestamps;
  m.gt.poses.reserve(matches.size());
  m.est.poses.reserve(matches.size());
  for (const PoseMatch& match : matches) {
    m.gt.poses.push_back(gt.poses.at(match.gt_index));
    m.est.poses.push_back(est.poses.at(match.est_index));
  }
  return m;
}

}  // namespace vio::core
