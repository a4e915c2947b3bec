// The front end on real EuRoC V1_01 images (parked MAV, 95 stereo frames): long stable tracks, stereo
// matches at plausible depth, high RANSAC inlier ratio; plus the gyro prior under a synthetic fast
// rotation and a darkened image.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <numbers>
#include <set>
#include <unordered_map>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "frontend_test_support.hpp"
#include "vio/core/frontend/front_end.hpp"

namespace vio::core {
namespace {

#define VIO_REQUIRE_EUROC(ds)                                                                             \
  auto ds = test::open_euroc_micro();                                                                     \
  if (!ds) GTEST_SKIP() << "EuRoC excerpt not found at " << test::euroc_micro_dir()                       \
                        << " (expected ../shared/data/euroc_micro_v101 beside the source tree)"

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

TEST(FrontEndEuroc, TracksSurviveTheParkedExcerptWithStableIdsAndStereo) {
  VIO_REQUIRE_EUROC(ds);
  const StereoRig rig = test::euroc_rig();
  FrontEnd fe(FrontEndConfig{}, rig);
  ASSERT_EQ(ds->camera_count(), 2U);
  const drivers::EurocCamera& cam0 = ds->camera(0);
  const drivers::EurocCamera& cam1 = ds->camera(1);
  const std::size_t n = std::min(cam0.frames().size(), cam1.frames().size());
  ASSERT_GE(n, 95U);
  const Eigen::Matrix3d R_i_c = rig.cam0.T_i_c.linear();
  // The MAV is parked over the whole excerpt, so the mean gyro reading over it is the gyro bias (what
  // the static initialiser estimates); uncorrected, V1_01's bias (~0.08 rad/s about one axis) would be
  // a 2 px rotation error per frame that the 2-point RANSAC, which trusts the rotation, cannot absorb.
  Eigen::Vector3d bias_rps = Eigen::Vector3d::Zero();
  std::size_t bias_n = 0;
  for (const auto& row : ds->imu()) {
    if (row.t_ns < cam0.frames().front().t_ns || row.t_ns > cam0.frames()[n - 1].t_ns) continue;
    bias_rps += Eigen::Vector3d(row.gyro_rps[0], row.gyro_rps[1], row.gyro_rps[2]);
    ++bias_n;
  }
  ASSERT_GT(bias_n, 100U);
  bias_rps /= static_cast<double>(bias_n);
  std::vector<drivers::EurocImuRow> imu = ds->imu();
  for (auto& row : imu)
    for (int a = 0; a < 3; ++a) row.gyro_rps[static_cast<std::size_t>(a)] -= bias_rps[a];
  std::printf("gyro bias over the excerpt: %.4f %.4f %.4f rad/s\n", bias_rps.x(), bias_rps.y(), bias_rps.z());
  const Eigen::Isometry3d T_c1_c0 = rig.T_c1_c0();

  std::set<uint64_t> first_ids;
  std::unordered_map<uint64_t, std::pair<Eigen::Vector2d, int>> prev;  // id -> (uv, track length)
  std::size_t klt_total = 0, inlier_total = 0, stereo_attempted = 0, stereo_matched = 0;
  std::vector<double> depths_m, disparities_px, stereo_epi_px, motion_px;
  std::size_t depth_plausible = 0;
  TrackedFrame f;
  for (std::size_t k = 0; k < n; ++k) {
    ASSERT_EQ(cam0.frames()[k].t_ns, cam1.frames()[k].t_ns);
    const cv::Mat img0 = cam0.load_image(k);
    const cv::Mat img1 = cam1.load_image(k);
    const Eigen::Matrix3d R =
        k == 0 ? Eigen::Matrix3d::Identity()
               : test::gyro_rotation_c_now_c_prev(imu, cam0.frames()[k - 1].t_ns, cam0.frames()[k].t_ns, R_i_c);
    fe.process(cam0.frames()[k].t_ns, img0, &img1, R, f);
    if (k == 0) {
      EXPECT_GE(f.features.size(), 140U) << "frame 0 should be filled to ~150 features";
      for (const auto& ft : f.features) first_ids.insert(ft.id);
    } else {
      klt_total += f.stats.klt_tracked;
      inlier_total += f.stats.tracked;
    }
    std::set<uint64_t> seen;
    std::unordered_map<uint64_t, std::pair<Eigen::Vector2d, int>> cur;
    for (const auto& ft : f.features) {
      ASSERT_TRUE(seen.insert(ft.id).second) << "duplicate id " << ft.id << " in frame " << k;
      const auto it = prev.find(ft.id);
      if (it != prev.end()) {
        EXPECT_EQ(ft.track_length, it->second.second + 1) << "id " << ft.id;
        motion_px.push_back((ft.uv_px - it->second.first).norm());
      } else {
        EXPECT_EQ(ft.track_length, 1) << "id " << ft.id << " appeared without history in frame " << k;
      }
      cur[ft.id] = {ft.uv_px, ft.track_length};
      // Undistorted coordinates agree with the pixel through the camera model.
      Eigen::Vector2d uv;
      ASSERT_TRUE(fe.cam0().project(ft.xy.homogeneous(), uv));
      EXPECT_LT((uv - ft.uv_px).norm(), 1e-3);
      if (ft.right.valid) {
        // Depth along the cam0 ray from the two rays (least squares), as the smoother would initialise.
        Eigen::Matrix<double, 3, 2> A;
        A.col(0) = T_c1_c0.linear() * ft.xy.homogeneous();
        A.col(1) = -ft.right.xy.homogeneous();
        const Eigen::Vector2d d = (A.transpose() * A).ldlt().solve(-A.transpose() * T_c1_c0.translation());
        depths_m.push_back(d.x());
        depth_plausible += (d.x() > 0.5 && d.x() < 15.0) ? 1U : 0U;  // a Vicon room: walls 1-8 m away
        disparities_px.push_back(ft.uv_px.x() - ft.right.uv_px.x());
        stereo_epi_px.push_back(ft.right.epipolar_error_px);
      }
    }
    prev = std::move(cur);
    stereo_attempted += f.stats.stereo_attempted;
    stereo_matched += f.stats.stereo_matched;
  }
  std::size_t survived = 0;
  for (const auto& ft : f.features) survived += first_ids.count(ft.id);
  const double survival = static_cast<double>(survived) / static_cast<double>(first_ids.size());
  const double inlier_ratio = static_cast<double>(inlier_total) / static_cast<double>(klt_total);
  const double stereo_ratio = static_cast<double>(stereo_matched) / static_cast<double>(stereo_attempted);
  std::printf(
      "EuRoC V1_01 %zu frames: frame-0 features %zu, alive at last frame %zu (%.1f %%), features at last frame %zu\n"
      "  RANSAC inliers %zu / %zu KLT tracks (%.2f %%), median frame-to-frame motion %.3f px\n"
      "  stereo matched %zu / %zu (%.1f %%), median depth %.2f m, median disparity %.1f px, median epipolar %.3f px, "
      "depth in 0.5-15 m: %.1f %%\n",
      n, first_ids.size(), survived, 100.0 * survival, f.features.size(), inlier_total, klt_total,
      100.0 * inlier_ratio, median(motion_px), stereo_matched, stereo_attempted, 100.0 * stereo_ratio,
      median(depths_m), median(disparities_px), median(stereo_epi_px),
      100.0 * static_cast<double>(depth_plausible) / static_cast<double>(depths_m.size()));
  EXPECT_GE(survival, 0.80);
  EXPECT_GE(inlier_ratio, 0.95);
  EXPECT_LT(median(motion_px), 0.5) << "the MAV is parked: tracks should hardly move";
  EXPECT_GE(stereo_ratio, 0.60);
  EXPECT_GE(static_cast<double>(depth_plausible), 0.9 * static_cast<double>(depths_m.size()));
  EXPECT_LT(median(stereo_epi_px), 0.5);
}

// H = K R K^-1 maps a pinhole image to the image a camera rotated by R (p' = R p) would see.
cv::Mat rotate_pinhole_image(const cv::Mat& img, const CameraCalibration& c, const Eigen::Matrix3d& R) {
  Eigen::Matrix3d K;
  K << c.fx_px, 0, c.cx_px, 0, c.fy_px, c.cy_px, 0, 0, 1;
  const Eigen::Matrix3d H = K * R * K.inverse();
  cv::Mat Hcv(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int col = 0; col < 3; ++col) Hcv.at<double>(r, col) = H(r, col);
  cv::Mat out;
  cv::warpPerspective(img, out, Hcv, img.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
  return out;
}

TEST(FrontEndEuroc, GyroPredictionKeepsTracksUnderFastRotation) {
  VIO_REQUIRE_EUROC(ds);
  // The real image treated as a distortion-free pinhole image, so the rotation warp is exact.
  CameraCalibration pin = test::euroc_rig().cam0;
  pin.model = CameraModelType::kPinhole;
  pin.distortion = {0.0, 0.0, 0.0, 0.0};
  const cv::Mat img0 = ds->camera(0).load_image(0);
  // 12 deg of yaw in one 50 ms frame (240 deg/s): ~100 px of image motion, beyond what the 3-level
  // pyramid recovers from a zero-motion guess. Even with an exact guess some features are lost: a
  // rotation's homography scales patches by 1 / (cos a - x sin a)^2 (up to 1.4x at the image edge
  // here), which the translation-only LK model does not follow.
  const Eigen::Matrix3d R = Eigen::AngleAxisd(12.0 * std::numbers::pi / 180.0, Eigen::Vector3d::UnitY())
                                .toRotationMatrix();
  const cv::Mat img1 = rotate_pinhole_image(img0, pin, R);
  const CameraModel model(pin);

  auto run = [&](bool use_prior, double* median_err_px, int backward_levels = -1) {
    FrontEndConfig cfg;
    cfg.klt.use_rotation_prior = use_prior;
    cfg.klt.backward_pyramid_levels = backward_levels;
    FrontEnd fe(cfg, pin);
    const TrackedFrame f0 = fe.process(0, img0, nullptr, Eigen::Matrix3d::Identity());
    const TrackedFrame f1 = fe.process(50'000'000, img1, nullptr, R);
    std::unordered_map<uint64_t, Eigen::Vector2d> truth;  // id -> where the warp put the feature
    for (const auto& ft : f0.features) {
      Eigen::Vector2d uv;
      if (model.project(R * ft.xy.homogeneous(), uv) && model.in_image(uv, 15.0)) truth[ft.id] = uv;
    }
    std::size_t good = 0;
    std::vector<double> err;
    std::printf("  f1: %zu tracked of %zu (fb %zu, border %zu, ransac %zu)\n", f1.stats.tracked, f1.stats.previous,
                f1.stats.fb_rejected, f1.stats.border_rejected, f1.stats.ransac_outliers);
    for (const auto& ft : f1.features) {
      const auto it = truth.find(ft.id);
      if (it == truth.end()) continue;
      const double e = (ft.uv_px - it->second).norm();
      err.push_back(e);
      good += e < 1.0 ? 1U : 0U;
    }
    *median_err_px = median(err);
    std::printf("  prior %s, backward levels %d: %zu of %zu visible features tracked within 1 px (median error %.3f px)\n",
                use_prior ? "on " : "off", backward_levels, good, truth.size(), *median_err_px);
    return static_cast<double>(good) / static_cast<double>(truth.size());
  };
  double err_on = 0.0, err_off = 0.0;
  const double with_prior = run(true, &err_on);
  const double without_prior = run(false, &err_off);
  EXPECT_GE(with_prior, 0.55);
  EXPECT_LT(err_on, 0.3);
  EXPECT_LT(without_prior, 0.5 * with_prior) << "the prediction should be what keeps the tracks";
  // The round trip's backward pass on the base image only (klt.backward_pyramid_levels 0): it starts
  // where it must return, so a right forward track needs no coarse level; the tracks kept are as many
  // and as good.
  double err_b0 = 0.0;
  const double with_prior_b0 = run(true, &err_b0, 0);
  EXPECT_GE(with_prior_b0, 0.95 * with_prior);
  EXPECT_LT(err_b0, 0.3);
}

// The front end's own CLAHE (preallocated, no thread pool) must be cv::CLAHE's output bit for bit:
// on the real image, a darkened one, and a crop not divisible into the tiles (reflect-101 padding).
TEST(FrontEndEuroc, ClaheMatchesOpenCvExactly) {
  VIO_REQUIRE_EUROC(ds);
  const cv::Mat img = ds->camera(0).load_image(0);
  cv::Mat dark;
  img.convertTo(dark, CV_8U, 0.15);
  const cv::Mat crop = img(cv::Rect(13, 7, 701, 457)).clone();
  for (const auto& [clip, tiles] : {std::pair{3.0, 8}, std::pair{2.0, 5}, std::pair{40.0, 3}}) {
    IlluminationConfig cfg;
    cfg.mode = IlluminationNormalization::kClahe;
    cfg.clahe_clip_limit = clip;
    cfg.clahe_tiles = tiles;
    IlluminationNormalizer mine(cfg);
    const cv::Ptr<cv::CLAHE> ref = cv::createCLAHE(clip, cv::Size(tiles, tiles));
    for (const cv::Mat* m : std::initializer_list<const cv::Mat*>{&img, &dark, &crop, &img}) {  // back to the first size: tables rebuilt
      cv::Mat out, expected;
      mine.apply(*m, out);
      ref->apply(*m, expected);
      ASSERT_EQ(out.size(), expected.size());
      EXPECT_EQ(cv::countNonZero(out != expected), 0)
          << "clip " << clip << ", " << tiles << " tiles, " << m->cols << "x" << m->rows;
    }
  }
}

TEST(FrontEndEuroc, IlluminationNormalisationKeepsFeaturesInADarkImage) {
  VIO_REQUIRE_EUROC(ds);
  const CameraCalibration cam = test::euroc_rig().cam0;
  const cv::Mat img = ds->camera(0).load_image(0);
  cv::Mat dark;
  img.convertTo(dark, CV_8U, 0.15);
  auto count = [&](const cv::Mat& m, IlluminationNormalization mode) {
    FrontEndConfig cfg;
    cfg.illumination.mode = mode;
    FrontEnd fe(cfg, cam);
    return fe.process(0, m, nullptr, Eigen::Matrix3d::Identity()).features.size();
  };
  const std::size_t bright_none = count(img, IlluminationNormalization::kNone);
  const std::size_t dark_none = count(dark, IlluminationNormalization::kNone);
  const std::size_t dark_clahe = count(dark, IlluminationNormalization::kClahe);
  const std::size_t dark_hist = count(dark, IlluminationNormalization::kHistogramEqualize);
  std::printf("features: original/no normalisation %zu, x0.15/none %zu, x0.15/CLAHE %zu, x0.15/equalizeHist %zu\n",
              bright_none, dark_none, dark_clahe, dark_hist);
  EXPECT_GE(dark_clahe, 100U);
  EXPECT_GE(dark_hist, 100U);
  EXPECT_LT(dark_none, dark_clahe) << "the absolute Shi-Tomasi floor should starve the unnormalised dark image";
}

TEST(FrontEndEuroc, RejectsWrongImages) {
  const CameraCalibration cam = test::euroc_rig().cam0;
  FrontEnd fe(FrontEndConfig{}, cam);
  const cv::Mat small(100, 100, CV_8UC1, cv::Scalar(0));
  EXPECT_THROW(fe.process(0, small, nullptr, Eigen::Matrix3d::Identity()), std::invalid_argument);
  const cv::Mat color(480, 752, CV_8UC3, cv::Scalar(0, 0, 0));
  EXPECT_THROW(fe.process(0, color, nullptr, Eigen::Matrix3d::Identity()), std::invalid_argument);
  const cv::Mat ok(480, 752, CV_8UC1, cv::Scalar(0));
  EXPECT_NO_THROW(fe.process(10, ok, nullptr, Eigen::Matrix3d::Identity()));
  EXPECT_THROW(fe.process(10, ok, nullptr, Eigen::Matrix3d::Identity()), std::invalid_argument);  // same t_ns
}

}  // namespace
}  // namespace vio::core
