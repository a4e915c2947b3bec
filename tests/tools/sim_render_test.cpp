// The renderer against the camera model: a Gaussian dot painted at a known 3D point must render
// (intensity centroid) at CameraModel::project of that point, through EuRoC cam0's strong radtan
// distortion, including near the image corners.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "vio/core/camera/camera_model.hpp"
#include "vio/tools/sim/camera_renderer.hpp"
#include "vio/tools/sim/simulation_config.hpp"

namespace vio::tools {
namespace {

Scene flat_room() {
  Scene s;
  s.room.min_m = Eigen::Vector3f(-5.0f, -8.0f, -5.0f);
  s.room.max_m = Eigen::Vector3f(5.0f, 8.0f, 6.0f);
  s.flat_albedo = true;
  s.flat_albedo_value = 0.1f;
  s.textures.push_back(make_procedural_texture(4, 1));
  return s;
}

// Camera at (0, 0, 1) looking along world +x (camera x = world -y, camera y = world -z).
Eigen::Isometry3d camera_pose() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  Eigen::Matrix3d R;
  R.col(0) = -Eigen::Vector3d::UnitY();
  R.col(1) = -Eigen::Vector3d::UnitZ();
  R.col(2) = Eigen::Vector3d::UnitX();
  T.linear() = (Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitZ()) * R).eval();  // slightly oblique to the wall
  T.translation() = Eigen::Vector3d(0.0, 0.0, 1.0);
  return T;
}

TEST(SimRender, DotRendersAtItsProjectedPixelThroughDistortion) {
  const core::CameraCalibration calib = euroc_cam0_calibration();
  const core::CameraModel model(calib);
  PhotometricModel photo;
  photo.noise = false;
  photo.vignetting = 0.0;
  const Eigen::Isometry3d T_w_c = camera_pose();
  // Target pixels from the centre to near the corners (where radtan moves pixels by ~50 px).
  const Eigen::Vector2d targets[] = {{367.0, 248.0}, {100.3, 80.7}, {680.6, 430.2}, {40.2, 450.9}, {700.0, 30.5}};
  for (const Eigen::Vector2d& target : targets) {
    Scene scene = flat_room();
    // The dot lies on the wall x = 5 along the ray of the target pixel.
    const Eigen::Vector3d d = T_w_c.linear() * model.unproject(target);
    const double s = (5.0 - T_w_c.translation().x()) / d.x();
    const Eigen::Vector3d P = T_w_c.translation() + s * d;
    const double sigma_px = 1.6;
    SceneDot dot;
    dot.centre_m = P.cast<float>();
    dot.sigma_m = static_cast<float>(sigma_px * s / calib.fx_px);
    dot.amplitude = 0.8f;
    scene.dots.push_back(dot);
    CameraRenderer renderer(calib, scene, photo);
    std::vector<float> radiance(renderer.pixel_count(), 0.0f);
    renderer.accumulate(T_w_c, 1.0f, radiance);

    Eigen::Vector2d expected;
    ASSERT_TRUE(model.project(T_w_c.inverse() * P, expected));
    // Background: the flat wall's radiance away from the dot.
    const int bu = static_cast<int>(expected.x()) + 20 < 740 ? static_cast<int>(expected.x()) + 20 : static_cast<int>(expected.x()) - 20;
    const float background = radiance[static_cast<std::size_t>(static_cast<int>(expected.y()) * 752 + bu)];
    double sw = 0.0, su = 0.0, sv = 0.0;
    const int r = 9;
    for (int v = static_cast<int>(expected.y()) - r; v <= static_cast<int>(expected.y()) + r; ++v) {
      for (int u = static_cast<int>(expected.x()) - r; u <= static_cast<int>(expected.x()) + r; ++u) {
        if (u < 0 || v < 0 || u >= 752 || v >= 480) continue;
        const double w = std::max(0.0f, radiance[static_cast<std::size_t>(v * 752 + u)] - background);
        sw += w;
        su += w * u;
        sv += w * v;
      }
    }
    ASSERT_GT(sw, 1.0) << "dot not visible near " << expected.transpose();
    const Eigen::Vector2d centroid(su / sw, sv / sw);
    std::printf("dot at (%.1f, %.1f): centroid error %.4f px\n", expected.x(), expected.y(), (centroid - expected).norm());
    EXPECT_LT((centroid - expected).norm(), 0.1) << "target " << target.transpose() << " expected " << expected.transpose()
                                                 << " centroid " << centroid.transpose();
  }
}

TEST(SimRender, UndistortedProjectionWouldMissTheDot) {
  // The test above can fail: ignoring the distortion moves a corner point by tens of pixels.
  const core::CameraCalibration calib = euroc_cam0_calibration();
  core::CameraCalibration pinhole = calib;
  pinhole.model = core::CameraModelType::kPinhole;
  pinhole.distortion = {0.0, 0.0, 0.0, 0.0};
  const core::CameraModel with(calib), without(pinhole);
  const Eigen::Vector3d p = with.unproject(Eigen::Vector2d(40.2, 450.9));
  Eigen::Vector2d uv;
  ASSERT_TRUE(without.project(p, uv));
  EXPECT_GT((uv - Eigen::Vector2d(40.2, 450.9)).norm(), 10.0);
}

TEST(SimRender, DevelopAppliesGainVignettingAndNoise) {
  const core::CameraCalibration calib = euroc_cam0_calibration();
  Scene scene = flat_room();
  PhotometricModel photo;
  photo.vignetting = 0.3;
  CameraRenderer renderer(calib, scene, photo);
  const std::vector<float> radiance(renderer.pixel_count(), 0.5f);
  cv::Mat a, b, c;
  renderer.develop(radiance, 1.0, 42, a);
  renderer.develop(radiance, 1.0, 42, b);
  renderer.develop(radiance, 1.0, 43, c);
  EXPECT_EQ(cv::countNonZero(a != b), 0) << "same frame seed, same noise";
  EXPECT_GT(cv::countNonZero(a != c), 1000) << "different seed, different noise";
  // Centre vs corner: the cos^4 falloff darkens the corners.
  double centre = 0.0, corner = 0.0;
  for (int v = 0; v < 10; ++v)
    for (int u = 0; u < 10; ++u) {
      centre += a.at<uint8_t>(235 + v, 362 + u);
      corner += a.at<uint8_t>(v, u);
    }
  EXPECT_NEAR(centre / 100.0, 0.5 * photo.dn_per_radiance, 2.0);
  EXPECT_LT(corner / 100.0, 0.85 * centre / 100.0);
  // Temporal noise std at the centre: sqrt(read^2 + k DN).
  double sum = 0.0, sum2 = 0.0;
  const int n = 200;
  for (int f = 0; f < n; ++f) {
    cv::Mat img;
    renderer.develop(radiance, 1.0, 1000 + static_cast<uint64_t>(f), img);
    const double x = img.at<uint8_t>(240, 367);
    sum += x;
    sum2 += x * x;
  }
  const double sd = std::sqrt(sum2 / n - (sum / n) * (sum / n));
  const double expected = std::sqrt(photo.read_noise_dn * photo.read_noise_dn + photo.shot_noise_gain * 0.5 * photo.dn_per_radiance);
  EXPECT_NEAR(sd, expected, 0.25 * expected);
}

}  // namespace
}  // namespace vio::tools
