// Heap allocations per FrontEnd::process() call on real EuRoC frames, measured with the operator-new
// counting of vio::rt_alloc_guard (own executable: it replaces the global operator new). OpenCV's
// pyramid / CLAHE / KLT internals allocate, so this reports the count instead of asserting zero; what
// is asserted is that the front end's own output and state buffers are reused.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <vector>

#include <opencv2/core/utility.hpp>

#include "frontend_test_support.hpp"
#include "vio/core/frontend/front_end.hpp"
#include "vio/rt/alloc_guard.hpp"

namespace vio::core {
namespace {

// cv_threads: cv::setNumThreads() for the run (-1 = OpenCV's default pool, 1 = sequential, what the
// firmware's single RT thread should use); restored to the default afterwards.
void measure(bool stereo, int cv_threads) {
  auto ds = test::open_euroc_micro();
  if (!ds) GTEST_SKIP() << "EuRoC excerpt not found at " << test::euroc_micro_dir();
  ASSERT_EQ(ds->camera_count(), 2U);
  const StereoRig rig = test::euroc_rig();
  FrontEnd fe = stereo ? FrontEnd(FrontEndConfig{}, rig) : FrontEnd(FrontEndConfig{}, rig.cam0);
  cv::setNumThreads(cv_threads);
  TrackedFrame out;
  out.features.reserve(fe.config().detector.max_features);
  const TrackedFeature* data = out.features.data();
  std::vector<std::size_t> allocs;
  const std::size_t n = 40;
  for (std::size_t k = 0; k < n; ++k) {
    const cv::Mat img0 = ds->camera(0).load_image(k);
    const cv::Mat img1 = ds->camera(1).load_image(k);
    std::size_t a = 0;
    {
      rt::AllocGuard guard;
      fe.process(ds->camera(0).frames()[k].t_ns, img0, stereo ? &img1 : nullptr, Eigen::Matrix3d::Identity(), out);
      a = guard.allocations();
    }
    if (k >= 2) allocs.push_back(a);  // frame 0 sizes the pyramids, frame 1 the tracking scratch
    ASSERT_GE(out.features.size(), 100U);
  }
  EXPECT_EQ(out.features.data(), data) << "the output vector should be reused, not regrown";
  std::sort(allocs.begin(), allocs.end());
  cv::setNumThreads(-1);
  std::printf("%s, cv threads %d: operator new calls per frame (steady state, %zu frames): min %zu, median %zu, max %zu\n",
              stereo ? "stereo" : "mono", cv_threads, allocs.size(), allocs.front(), allocs[allocs.size() / 2],
              allocs.back());
}

TEST(FrontEndAlloc, MonoAllocationsPerFrame) { measure(false, -1); }
TEST(FrontEndAlloc, StereoAllocationsPerFrame) { measure(true, -1); }
TEST(FrontEndAlloc, MonoAllocationsPerFrameOpenCvSequential) { measure(false, 1); }
TEST(FrontEndAlloc, StereoAllocationsPerFrameOpenCvSequential) { measure(true, 1); }

}  // namespace
}  // namespace vio::core
