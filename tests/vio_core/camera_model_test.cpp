// Camera models: round trips over the whole image, analytic Jacobians against central differences,
// and OpenCV (cv::projectPoints / cv::fisheye::projectPoints) as an independent implementation.
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "vio/core/camera/camera_model.hpp"
#include "vio/core/camera/stereo_rig.hpp"

namespace vio::core {
namespace {

// EuRoC V1_01 cam0 (mav0/cam0/sensor.yaml).
CameraCalibration euroc_cam0() {
  CameraCalibration c;
  c.name = "euroc_cam0";
  c.model = CameraModelType::kPinholeRadtan;
  c.width_px = 752;
  c.height_px = 480;
  c.fx_px = 458.654;
  c.fy_px = 457.296;
  c.cx_px = 367.215;
  c.cy_px = 248.375;
  c.distortion = {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05};
  return c;
}

// TUM-VI style 512x512 fisheye (Kalibr pinhole-equidistant), ~190 deg-class lens.
CameraCalibration fisheye_cam() {
  CameraCalibration c;
  c.name = "fisheye";
  c.model = CameraModelType::kPinholeEquidistant;
  c.width_px = 512;
  c.height_px = 512;
  c.fx_px = 190.978;
  c.fy_px = 190.973;
  c.cx_px = 254.932;
  c.cy_px = 256.897;
  c.distortion = {0.0034823894, 0.0007150348, -0.0020532361, 0.0002029367};
  return c;
}

CameraCalibration plain_pinhole() {
  CameraCalibration c = euroc_cam0();
  c.name = "pinhole";
  c.model = CameraModelType::kPinhole;
  c.distortion = {0.0, 0.0, 0.0, 0.0};
  return c;
}

std::vector<CameraCalibration> all_models() { return {euroc_cam0(), fisheye_cam(), plain_pinhole()}; }

// Pixel grid covering the full image including its border pixels and corners.
std::vector<Eigen::Vector2d> image_grid(const CameraModel& cam, double step_px) {
  std::vector<Eigen::Vector2d> out;
  const double w = cam.width_px() - 1.0, h = cam.height_px() - 1.0;
  for (double v = 0.0;; v += step_px) {
    const double vv = std::min(v, h);
    for (double u = 0.0;; u += step_px) {
      const double uu = std::min(u, w);
      out.emplace_back(uu, vv);
      if (uu >= w) break;
    }
    if (vv >= h) break;
  }
  return out;
}

// Which pixels a pinhole model can see at all. The equidistant test lens has a field of view beyond
// 180 deg (TUM-VI class), so its image corners lie past theta = 90 deg, which a pinhole projection
// (z > 0) cannot represent: those must report non-convergence, everything up to 89 deg must work.
enum class Visibility { kInside, kBorderline, kOutside };
Visibility visibility(const CameraCalibration& c, const Eigen::Vector2d& uv) {
  if (c.model != CameraModelType::kPinholeEquidistant) return Visibility::kInside;
  const double theta_d = std::hypot((uv.x() - c.cx_px) / c.fx_px, (uv.y() - c.cy_px) / c.fy_px);
  const auto distorted = [&](double t) {
    const auto& k = c.distortion;
    return t * (1.0 + k[0] * std::pow(t, 2) + k[1] * std::pow(t, 4) + k[2] * std::pow(t, 6) + k[3] * std::pow(t, 8));
  };
  if (theta_d < distorted(89.0 * std::numbers::pi / 180.0)) return Visibility::kInside;
  if (theta_d > distorted(std::numbers::pi / 2.0)) return Visibility::kOutside;
  return Visibility::kBorderline;
}

TEST(CameraModel, PixelRoundTripOverWholeImage) {
  for (const CameraCalibration& calib : all_models()) {
    SCOPED_TRACE(calib.name);
    const CameraModel cam(calib);
    double worst_px = 0.0;
    std::size_t n = 0, outside = 0;
    for (const Eigen::Vector2d& uv : image_grid(cam, 4.0)) {
      bool converged = false;
      const Eigen::Vector3d bearing = cam.unproject(uv, &converged);
      const Visibility vis = visibility(calib, uv);
      if (vis == Visibility::kOutside) {
        EXPECT_FALSE(converged) << "pixel beyond 90 deg reported as converged: " << uv.transpose();
        ++outside;
        continue;
      }
      if (vis == Visibility::kBorderline) continue;
      ASSERT_TRUE(converged) << "undistortion did not converge at " << uv.transpose();
      EXPECT_NEAR(bearing.norm(), 1.0, 1e-12);
      Eigen::Vector2d uv2;
      ASSERT_TRUE(cam.project(bearing, uv2)) << uv.transpose();
      worst_px = std::max(worst_px, (uv2 - uv).norm());
      ++n;
    }
    EXPECT_GT(n, 10000u);
    EXPECT_LT(worst_px, 1e-6) << "worst pixel round-trip error over " << n << " pixels";
    if (calib.model == CameraModelType::kPinholeEquidistant) {
      EXPECT_GT(outside, 0u);  // the corners
    }
    std::printf("[ %s ] %zu pixels, worst round trip %.3g px, %zu beyond 90 deg\n", calib.name.c_str(), n,
                worst_px, outside);
  }
}

TEST(CameraModel, PointRoundTripRecoversBearing) {
  std::mt19937 rng(7);
  for (const CameraCalibration& calib : all_models()) {
    SCOPED_TRACE(calib.name);
    const CameraModel cam(calib);
    std::uniform_real_distribution<double> u(0.0, cam.width_px() - 1.0), v(0.0, cam.height_px() - 1.0);
    std::uniform_real_distribution<double> depth(0.2, 30.0);
    for (int i = 0; i < 2000; ++i) {
      // Build a point in the field of view from a pixel, then check project -> unproject.
      const Eigen::Vector2d px{u(rng), v(rng)};
      if (visibility(calib, px) != Visibility::kInside) continue;
      bool converged = false;
      const Eigen::Vector3d p_c = cam.unproject(px, &converged) * depth(rng);
      ASSERT_TRUE(converged);
      Eigen::Vector2d uv;
      ASSERT_TRUE(cam.project(p_c, uv));
      const Eigen::Vector3d back = cam.unproject(uv, &converged);
      ASSERT_TRUE(converged);
      EXPECT_LT((back - p_c.normalized()).norm(), 1e-9);
    }
  }
}

TEST(CameraModel, JacobianMatchesCentralDifferences) {
  std::mt19937 rng(11);
  for (const CameraCalibration& calib : all_models()) {
    SCOPED_TRACE(calib.name);
    const CameraModel cam(calib);
    std::uniform_real_distribution<double> u(0.0, cam.width_px() - 1.0), v(0.0, cam.height_px() - 1.0);
    std::uniform_real_distribution<double> depth(0.3, 20.0);
    double worst_rel = 0.0;
    for (int i = 0; i < 500; ++i) {
      const Eigen::Vector2d px{u(rng), v(rng)};
      if (visibility(calib, px) != Visibility::kInside) continue;
      const Eigen::Vector3d p = cam.unproject(px) * depth(rng);
      Eigen::Vector2d uv;
      Eigen::Matrix<double, 2, 3> J;
      ASSERT_TRUE(cam.project(p, uv, &J));
      Eigen::Matrix<double, 2, 3> J_num;
      const double h = 1e-6 * std::max(1.0, p.norm());
      for (int k = 0; k < 3; ++k) {
        Eigen::Vector3d dp = Eigen::Vector3d::Zero();
        dp(k) = h;
        Eigen::Vector2d plus, minus;
        ASSERT_TRUE(cam.project(p + dp, plus));
        ASSERT_TRUE(cam.project(p - dp, minus));
        J_num.col(k) = (plus - minus) / (2.0 * h);
      }
      worst_rel = std::max(worst_rel, (J - J_num).norm() / J.norm());
    }
    EXPECT_LT(worst_rel, 1e-6);
    std::printf("[ %s ] worst relative Jacobian error %.3g\n", calib.name.c_str(), worst_rel);
  }
}

TEST(CameraModel, DistortionJacobianMatchesCentralDifferences) {
  for (const CameraCalibration& calib : all_models()) {
    SCOPED_TRACE(calib.name);
    const CameraModel cam(calib);
    // Includes a point on the optical axis's neighbourhood, where the equidistant model switches to
    // its series branch.
    for (const Eigen::Vector2d& xy : {Eigen::Vector2d(0.31, -0.22), Eigen::Vector2d(-0.7, 0.45),
                                     Eigen::Vector2d(1e-5, 2e-5), Eigen::Vector2d(0.0, 0.6)}) {
      Eigen::Matrix2d J;
      cam.distort_normalised(xy, &J);
      Eigen::Matrix2d J_num;
      const double h = 1e-7;
      for (int k = 0; k < 2; ++k) {
        Eigen::Vector2d d = Eigen::Vector2d::Zero();
        d(k) = h;
        J_num.col(k) = (cam.distort_normalised(xy + d) - cam.distort_normalised(xy - d)) / (2.0 * h);
      }
      EXPECT_LT((J - J_num).norm() / J.norm(), 1e-6) << xy.transpose();
    }
  }
}

TEST(CameraModel, RadtanMatchesOpenCvProjectPoints) {
  const CameraCalibration calib = euroc_cam0();
  const CameraModel cam(calib);
  const cv::Matx33d K(calib.fx_px, 0.0, calib.cx_px, 0.0, calib.fy_px, calib.cy_px, 0.0, 0.0, 1.0);
  const cv::Vec4d dist(calib.distortion[0], calib.distortion[1], calib.distortion[2], calib.distortion[3]);
  std::vector<cv::Point3d> pts;
  std::vector<Eigen::Vector2d> ours;
  for (const Eigen::Vector2d& uv : image_grid(cam, 37.0)) {
    const Eigen::Vector3d p = cam.unproject(uv) * 3.5;
    pts.emplace_back(p.x(), p.y(), p.z());
    Eigen::Vector2d q;
    ASSERT_TRUE(cam.project(p, q));
    ours.push_back(q);
  }
  std::vector<cv::Point2d> theirs;
  cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, dist, theirs);
  ASSERT_EQ(theirs.size(), ours.size());
  for (std::size_t i = 0; i < ours.size(); ++i) {
    EXPECT_NEAR(ours[i].x(), theirs[i].x, 1e-6);
    EXPECT_NEAR(ours[i].y(), theirs[i].y, 1e-6);
  }
  // And undistortion against cv::undistortPoints (normalised output).
  std::vector<cv::Point2d> pix, und;
  for (const auto& q : ours) pix.emplace_back(q.x(), q.y());
  cv::undistortPoints(pix, und, K, dist, cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-14));
  for (std::size_t i = 0; i < pix.size(); ++i) {
    Eigen::Vector2d xy;
    ASSERT_TRUE(cam.undistort_to_normalised(ours[i], xy));
    EXPECT_NEAR(xy.x(), und[i].x, 1e-6);
    EXPECT_NEAR(xy.y(), und[i].y, 1e-6);
  }
}

TEST(CameraModel, EquidistantMatchesOpenCvFisheye) {
  const CameraCalibration calib = fisheye_cam();
  const CameraModel cam(calib);
  const cv::Matx33d K(calib.fx_px, 0.0, calib.cx_px, 0.0, calib.fy_px, calib.cy_px, 0.0, 0.0, 1.0);
  const cv::Vec4d dist(calib.distortion[0], calib.distortion[1], calib.distortion[2], calib.distortion[3]);
  std::vector<cv::Point3d> pts;
  std::vector<Eigen::Vector2d> ours;
  for (const Eigen::Vector2d& uv : image_grid(cam, 29.0)) {
    if (visibility(calib, uv) != Visibility::kInside) continue;
    const Eigen::Vector3d p = cam.unproject(uv) * 2.0;
    pts.emplace_back(p.x(), p.y(), p.z());
    Eigen::Vector2d q;
    ASSERT_TRUE(cam.project(p, q));
    ours.push_back(q);
  }
  std::vector<cv::Point2d> theirs;
  cv::fisheye::projectPoints(pts, theirs, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, dist);
  ASSERT_EQ(theirs.size(), ours.size());
  for (std::size_t i = 0; i < ours.size(); ++i) {
    EXPECT_NEAR(ours[i].x(), theirs[i].x, 1e-6);
    EXPECT_NEAR(ours[i].y(), theirs[i].y, 1e-6);
  }
}

TEST(CameraModel, RejectsPointsBehindTheCamera) {
  for (const CameraCalibration& calib : all_models()) {
    const CameraModel cam(calib);
    Eigen::Vector2d uv;
    EXPECT_FALSE(cam.project({0.1, 0.2, -1.0}, uv)) << calib.name;
    EXPECT_FALSE(cam.project({0.1, 0.2, 0.0}, uv)) << calib.name;
    EXPECT_FALSE(cam.project({0.0, 0.0, std::nan("")}, uv)) << calib.name;
    EXPECT_TRUE(cam.project({0.1, 0.2, 1.0}, uv)) << calib.name;
  }
}

TEST(CameraModel, RadtanFoldBoundsTheValidRegion) {
  // k1 = -0.5: d/dr [r (1 - 0.5 r^2)] = 1 - 1.5 r^2 vanishes at r = sqrt(2/3); beyond it the model
  // folds back and a pixel has two preimages.
  CameraCalibration calib = euroc_cam0();
  calib.distortion = {-0.5, 0.0, 0.0, 0.0};
  const CameraModel cam(calib);
  Eigen::Vector2d uv;
  EXPECT_TRUE(cam.project({0.8, 0.0, 1.0}, uv));
  EXPECT_FALSE(cam.project({0.83, 0.0, 1.0}, uv));
  EXPECT_FALSE(cam.project({2.0, 0.0, 1.0}, uv));
  // The largest distorted radius is r (1 - 0.5 r^2) at r = sqrt(2/3): 0.5443. A pixel farther out has
  // no preimage; the solver must say so instead of returning a wrong bearing as converged.
  bool converged = true;
  cam.unproject({calib.cx_px + 0.56 * calib.fx_px, calib.cy_px}, &converged);
  EXPECT_FALSE(converged);
  cam.unproject({calib.cx_px + 0.5 * calib.fx_px, calib.cy_px}, &converged);
  EXPECT_TRUE(converged);
}

TEST(CameraModel, EquidistantFoldBoundsTheValidRegion) {
  // k1 = -0.3: d theta_d / d theta = 1 - 0.9 theta^2 vanishes at theta = 1.054 rad.
  CameraCalibration calib = fisheye_cam();
  calib.distortion = {-0.3, 0.0, 0.0, 0.0};
  const CameraModel cam(calib);
  Eigen::Vector2d uv;
  EXPECT_TRUE(cam.project({std::tan(1.0), 0.0, 1.0}, uv));
  EXPECT_FALSE(cam.project({std::tan(1.1), 0.0, 1.0}, uv));
}

TEST(CameraModel, PrincipalPointIsTheOpticalAxis) {
  for (const CameraCalibration& calib : all_models()) {
    const CameraModel cam(calib);
    bool converged = false;
    const Eigen::Vector3d b = cam.unproject({calib.cx_px, calib.cy_px}, &converged);
    EXPECT_TRUE(converged);
    EXPECT_LT((b - Eigen::Vector3d::UnitZ()).norm(), 1e-12) << calib.name;
  }
}

TEST(CameraModel, RejectsUnusableIntrinsics) {
  CameraCalibration c = euroc_cam0();
  c.fx_px = 0.0;
  EXPECT_THROW(CameraModel{c}, std::invalid_argument);
  c = euroc_cam0();
  c.width_px = 0;
  EXPECT_THROW(CameraModel{c}, std::invalid_argument);
  c = euroc_cam0();
  c.distortion[1] = std::nan("");
  EXPECT_THROW(CameraModel{c}, std::invalid_argument);
}

TEST(StereoRig, RelativePoseComesFromTheTwoExtrinsics) {
  StereoRig rig{euroc_cam0(), euroc_cam0()};
  rig.cam1.T_i_c.translation() = Eigen::Vector3d(0.0, 0.11, 0.0);
  rig.cam1.T_i_c.linear() = Eigen::AngleAxisd(0.01, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d p_c0(0.3, -0.1, 2.0);
  const Eigen::Vector3d p_i = rig.cam0.T_i_c * p_c0;
  EXPECT_LT((rig.T_c1_c0() * p_c0 - rig.cam1.T_i_c.inverse() * p_i).norm(), 1e-12);
  EXPECT_NEAR(rig.baseline_m(), 0.11, 1e-12);
}

}  // namespace
}  // namespace vio::core
