// Fault matrix, camera input and camera time (issue 7), beside vi_estimator_faults_test's black,
// dark, frozen and 50 %-dropped frames: 10 % dropped frames, saturated frames, 2 s with no frames at
// all, truncated and wrong-size image files, a 20 ms camera-IMU time offset and a wrong extrinsic. vio-sim corridor
// recordings (cameras at 376x240) replayed through the pipeline with the visual-inertial estimator.
// For each case: no hang, a pose for every IMU sample, status truthful (inertial_only while vision is
// gone, never lost), tracking back within a stated time, no reset, the ATE within a stated bound, and
// the published trajectory intact.
#include <gtest/gtest.h>

#include <fstream>
#include <functional>
#include <set>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "fault_case_support.hpp"
#include "vio/core/imu/so3.hpp"

namespace vio::firmware {
namespace {
using namespace test;

struct CameraCase {
  FaultReplay f;
  VisualInertialEstimatorCounters counters;
  tools::SimulationStats injected;
  double time_offset_ms = 0.0;  // the estimator's at the end
  double time_offset_sigma_ms = 0.0;
  Eigen::Matrix<double, 6, 1> extrinsic_correction = Eigen::Matrix<double, 6, 1>::Zero();  // the estimator's at the end
  Eigen::Matrix<double, 6, 1> extrinsic_sigma = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Isometry3d T_i_c_end = Eigen::Isometry3d::Identity();  // the extrinsic the smoother ended with
};

fs::path case_dir(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) /
                       (name + "_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()));
  fs::remove_all(dir);
  return dir;
}

tools::SimulationStats simulate_into(const fs::path& dir, const tools::SimulationConfig& c) {
  tools::Simulator sim(c);
  tools::EurocDatasetSink sink(dir, c);
  return sim.run(sink);
}

// miscalibrate (optional) changes the camera calibration the estimator is given, configure its
// configuration.
CameraCase replay_case(const fs::path& dir, const char* what,
                       const std::function<void(core::CameraCalibration&)>& miscalibrate = {},
                       const std::function<void(VisualInertialEstimatorConfig&)>& configure = {}) {
  const core::ImuNoise noise = noise_of(dir);
  rt::LatestValue<StateSnapshot> state;
  core::CameraCalibration cam0 = cam0_of(dir);
  if (miscalibrate) miscalibrate(cam0);
  VisualInertialEstimatorConfig vc = fault_vi_config();
  if (configure) configure(vc);
  VisualInertialEstimator vi(vc, noise, cam0, state);
  CameraCase out;
  out.f = replay_faulty(dir, vi, state, noise);
  out.counters = vi.counters();
  out.time_offset_ms = 1e3 * vi.time_offset_s();
  out.time_offset_sigma_ms = 1e3 * vi.time_offset_sigma_s();
  out.extrinsic_correction = vi.extrinsic_correction();
  out.extrinsic_sigma = vi.extrinsic_sigma();
  out.T_i_c_end = vi.smoother().camera_extrinsic();
  print(what, out.f.r);
  print_transitions(out.f.r);
  return out;
}

CameraCase run_camera_case(const std::string& name, const std::string& faults, double duration_s = 12.0) {
  const fs::path dir = case_dir(name);
  const tools::SimulationStats injected = simulate_into(dir, fault_sim_config(faults, duration_s));
  CameraCase out = replay_case(dir, faults.c_str());
  out.injected = injected;
  fs::remove_all(dir);
  return out;
}

void expect_common(const CameraCase& c, double max_ate_m) {
  const ReplayResult& r = c.f.r;
  EXPECT_EQ(r.publisher.epochs, r.pipeline.imu_published) << "an epoch for every IMU sample";
  EXPECT_EQ(r.pipeline.imu_published, c.f.dataset_imu);
  EXPECT_EQ(r.pipeline.imu_dropped, 0U);
  EXPECT_EQ(r.publisher.poses_not_queued, 0U);
  EXPECT_EQ(status_share(r.publisher, EstimatorStatus::lost), 0.0);
  EXPECT_EQ(c.counters.resets, 0U);
  EXPECT_EQ(broken_poses(r), 0U);
  // No IMU fault: poses one IMU period apart from initialisation to the end (5 ms at 200 Hz).
  EXPECT_LT(max_pose_gap_s(r), 0.0051);
  EXPECT_GT(r.matched, 1000U);
  EXPECT_LT(r.ate_rmse_m, max_ate_m);
}

TEST(VisualInertialCameraInputFaults, TenPercentFramesDropped) {
  const CameraCase c = run_camera_case("vio_fw_vi_drop10", "drop=0.1");
  expect_common(c, 0.3);
  ASSERT_GT(c.injected.frames_dropped, 10U);
  EXPECT_EQ(c.f.r.pipeline.frames_processed, c.f.dataset_frames);
  const double tracking = status_share(c.f.r.publisher, EstimatorStatus::tracking);
  EXPECT_GT(tracking, 0.8);
  fault_table_row("camera: 10 % frames dropped (drop=0.1)", "never lost; no reset; tracking > 80 %; ATE < 0.3 m",
                  format("%zu of %zu frames dropped; ", c.injected.frames_dropped,
                         c.injected.frames_dropped + c.injected.frames_written) +
                      vi_measured(c.f, c.counters.resets));
}

TEST(VisualInertialCameraInputFaults, SaturatedFramesForOneSecond) {
  const CameraCase c = run_camera_case("vio_fw_vi_saturate", "saturate=5-6");
  expect_common(c, 0.3);
  // Gain x 20 clips most of the image to white; the darkest texture patches (a few blobs) keep some
  // contrast, so a little tracking is legitimate, but most of the second must be inertial_only.
  const std::vector<EstimatorStatus> during = statuses_in(c.f.r, 5.3, 6.0);
  ASSERT_FALSE(during.empty());
  const std::size_t tracking_during = count_status(during, EstimatorStatus::tracking);
  EXPECT_LT(tracking_during, during.size() / 2);
  EXPECT_EQ(tracking_during + count_status(during, EstimatorStatus::inertial_only), during.size());
  const double back = seconds_to_tracking(c.f.r, 6.0);
  EXPECT_LT(back, 1.5);
  fault_table_row("camera: saturated frames 1 s (saturate=5-6)",
                  "tracking < 50 % of 5.3-6 s (only dark blobs survive x20 gain), else inertial_only; never lost; no reset; tracking <= 1.5 s after; ATE < 0.3 m",
                  format("tracking poses in 5.3-6 s: %zu of %zu; tracking after %.2f s; ", tracking_during, during.size(),
                         back) +
                      vi_measured(c.f, c.counters.resets));
}

// A wrong camera-IMU extrinsic (issue 7 lists it as a way to provoke divergence): T_i_c rotated by
// 10 degrees about an oblique axis, and T_i_c given inverted (T_c_i, a common integration slip).
// Measured on this corridor: neither diverges (the forward flow of a corridor is weakly sensitive to
// the camera's rotation about its optical axis, and the smoother absorbs the rest into a larger
// reprojection error); accuracy degrades. What is asserted is what holds: no divergence, no reset,
// never lost, the ATE within a bound twice to four times that of the right calibration.
TEST(VisualInertialCameraInputFaults, WrongExtrinsicDegradesButDoesNotDiverge) {
  const fs::path dir = case_dir("vio_fw_vi_extrinsic");
  (void)simulate_into(dir, fault_sim_config("", 12.0));
  const CameraCase right = replay_case(dir, "T_i_c right");
  const CameraCase rotated = replay_case(dir, "T_i_c rotated 10 deg", [](core::CameraCalibration& cam) {
    const Eigen::Vector3d axis = Eigen::Vector3d(0.3, 1.0, 0.2).normalized();
    cam.T_i_c.linear() = cam.T_i_c.linear() * Eigen::AngleAxisd(10.0 * M_PI / 180.0, axis).toRotationMatrix();
  });
  const CameraCase inverted =
      replay_case(dir, "T_i_c inverted", [](core::CameraCalibration& cam) { cam.T_i_c = cam.T_i_c.inverse(); });
  fs::remove_all(dir);
  // Nor does the reprojection error tell them apart here (measured: mean 1.48 px right, 1.52 rotated,
  // 1.49 inverted; the tracker's noise dominates it): no residual-based alarm can flag this case, so
  // none is claimed. The statistic itself must be there and sane.
  for (const CameraCase* c : {&right, &rotated, &inverted}) {
    std::printf("reprojection rms: mean %.3f px, recent %.3f px\n", c->counters.reprojection_rms_px_mean,
                c->counters.reprojection_rms_px_recent);
  }
  EXPECT_GT(right.counters.reprojection_rms_px_mean, 0.1);
  EXPECT_LT(right.counters.reprojection_rms_px_mean, 3.0);
  expect_common(right, 0.1);
  expect_common(rotated, 0.3);
  expect_common(inverted, 0.3);
  EXPECT_GT(rotated.f.r.ate_rmse_m, right.f.r.ate_rmse_m) << "a wrong extrinsic cannot help";
  // The orientation the consumer gets is off by about the extrinsic's error: the window keeps the
  // camera's attitude to the map and the body's attitude to gravity consistent through T_i_c, so a
  // wrong T_i_c turns the published body orientation against the path it travels. Measured here:
  // rotation ATE 9.2 deg rotated, 2.1 deg inverted, 0.6 deg right; on the 60 s corridor 10 deg about
  // the camera's vertical gave 10.0 deg (0.5 deg right). This is the silent part of the fault with a
  // fixed extrinsic; refined online it goes (WrongExtrinsicIsRefinedOnline).
  EXPECT_LT(right.f.r.ate_rotation_rmse_deg, 2.0);
  EXPECT_GT(rotated.f.r.ate_rotation_rmse_deg, right.f.r.ate_rotation_rmse_deg);
  fault_table_row("calibration: T_i_c rotated 10 deg / given inverted (T_c_i)",
                  "no divergence: never lost, no reset, pose per sample; ATE < 0.3 m (right calibration < 0.1 m); "
                  "not detected: the orientation is off by about the error (rotation ATE measured)",
                  format("ATE rmse %.3f m / %.1f deg rotated, %.3f m / %.1f deg inverted, %.3f m / %.1f deg right; "
                         "resets %llu / %llu",
                         rotated.f.r.ate_rmse_m, rotated.f.r.ate_rotation_rmse_deg, inverted.f.r.ate_rmse_m,
                         inverted.f.r.ate_rotation_rmse_deg, right.f.r.ate_rmse_m, right.f.r.ate_rotation_rmse_deg,
                         static_cast<unsigned long long>(rotated.counters.resets),
                         static_cast<unsigned long long>(inverted.counters.resets)));
}

// The same 10 deg error with the extrinsic refined online (estimator.smoother.estimate_extrinsics).
// The corridor is a straight drive along the camera's optical axis: rotating the camera about that
// axis (with the map about the line it drives on) changes no image and no IMU sample, so that part of
// the extrinsic is unobservable here and stays where the prior (1 deg) holds it, give or take the
// estimator's drift; the other two axes are observed (the camera's view of the heading and the
// gravity-levelled map). Measured: 10 deg (2.8, 9.4, 1.9 about the camera's x, y, z) -> about 0.3,
// 0.4, 2.6 deg, and the published orientation is right again (rotation ATE 9.1 deg fixed -> 0.5-0.7).
TEST(VisualInertialCameraInputFaults, WrongExtrinsicIsRefinedOnline) {
  const fs::path dir = case_dir("vio_fw_vi_extrinsic_online");
  (void)simulate_into(dir, fault_sim_config("", 12.0));
  const Eigen::Isometry3d T_true = cam0_of(dir).T_i_c;
  auto online = [](VisualInertialEstimatorConfig& c) { c.smoother.estimate_extrinsics = true; };
  auto rotate = [](core::CameraCalibration& cam) {
    const Eigen::Vector3d axis = Eigen::Vector3d(0.3, 1.0, 0.2).normalized();
    cam.T_i_c.linear() = cam.T_i_c.linear() * Eigen::AngleAxisd(10.0 * M_PI / 180.0, axis).toRotationMatrix();
  };
  const CameraCase rotated = replay_case(dir, "T_i_c rotated 10 deg, refined online", rotate, online);
  const CameraCase right = replay_case(dir, "T_i_c right, refined online", {}, online);
  fs::remove_all(dir);
  auto rotation_error_deg = [&T_true](const CameraCase& c) {
    return core::so3_log(T_true.linear().transpose() * c.T_i_c_end.linear()).norm() * 180.0 / M_PI;
  };
  auto translation_error_m = [&T_true](const CameraCase& c) {
    return (c.T_i_c_end.translation() - T_true.translation()).norm();
  };
  // The error left, about the true camera's axes (z the optical axis).
  auto error_c_deg = [&T_true](const CameraCase& c) -> Eigen::Vector3d {
    return T_true.linear().transpose() * core::so3_log(c.T_i_c_end.linear() * T_true.linear().transpose()) * 180.0 / M_PI;
  };
  for (const CameraCase* c : {&rotated, &right}) {
    const Eigen::Vector3d e = error_c_deg(*c);
    std::printf("extrinsic at the end: %.3f deg (about the camera's x %.2f, y %.2f, z %.2f), %.4f m from the truth; "
                "correction %.3f deg, sigma %.3f deg / %.4f m\n",
                rotation_error_deg(*c), e.x(), e.y(), e.z(), translation_error_m(*c),
                c->extrinsic_correction.head<3>().norm() * 180.0 / M_PI, c->extrinsic_sigma.head<3>().norm() * 180.0 / M_PI,
                c->extrinsic_sigma.tail<3>().norm());
  }
  expect_common(rotated, 0.1);
  expect_common(right, 0.1);
  EXPECT_LT(rotated.f.r.ate_rotation_rmse_deg, 2.0) << "the published orientation is right again";
  EXPECT_LT(right.f.r.ate_rotation_rmse_deg, 2.0);
  for (const CameraCase* c : {&rotated, &right}) {
    const Eigen::Vector3d e = error_c_deg(*c);
    EXPECT_LT(std::abs(e.x()), 1.0) << "observed";
    EXPECT_LT(std::abs(e.y()), 1.0) << "observed";
    EXPECT_LT(std::abs(e.z()), 5.0) << "not observed: held by the prior";
    // The sigmas say which: two axes well below the prior's 1 deg, one at it.
    const Eigen::Vector3d sigma_deg = c->extrinsic_sigma.head<3>() * 180.0 / M_PI;
    int observed = 0;
    for (int i = 0; i < 3; ++i) observed += sigma_deg[i] < 0.5 ? 1 : 0;
    EXPECT_EQ(observed, 2) << sigma_deg.transpose();
    EXPECT_GT(sigma_deg.maxCoeff(), 0.5);
    EXPECT_LT(translation_error_m(*c), 0.02);
  }
  const Eigen::Vector3d er = error_c_deg(rotated), eg = error_c_deg(right);
  fault_table_row("calibration: T_i_c rotated 10 deg (2.8 / 9.4 / 1.9 about the camera's x / y / z), refined online "
                  "(estimate_extrinsics)",
                  "as above, ATE < 0.1 m; rotation ATE < 2 deg; the extrinsic within 1 deg of the truth about x and y "
                  "(observed), within 5 deg about the optical axis z (unobservable on a straight drive), also from the right one",
                  format("extrinsic error at the end %.2f / %.2f / %.2f deg (right calibration: %.2f / %.2f / %.2f); "
                         "ATE rmse %.3f m / %.1f deg (right calibration %.3f m / %.1f deg)",
                         er.x(), er.y(), er.z(), eg.x(), eg.y(), eg.z(), rotated.f.r.ate_rmse_m,
                         rotated.f.r.ate_rotation_rmse_deg, right.f.r.ate_rmse_m, right.f.r.ate_rotation_rmse_deg));
}

TEST(VisualInertialCameraInputFaults, TwoSecondsWithoutFrames) {
  // No frame at all in [5, 7] (missing from the csv, as when the driver delivers nothing): after its
  // vision timeout (0.5 s) the estimator dead-reckons and says inertial_only.
  const CameraCase c = run_camera_case("vio_fw_vi_camgap", "cam_gap=5-7");
  expect_common(c, 0.3);
  ASSERT_GE(c.injected.frames_gap, 39U);
  const VisualInertialEstimatorConfig vc = fault_vi_config();
  // From 0.3 s after the timeout: in this lossless replay the publisher thread may lag the estimator,
  // and the estimator's newest snapshot (dead reckoning, inertial_only) then waits until the samples
  // reach its time, so the status flips up to that lag late (155 ms seen with both cores busy; on the
  // board the publisher is the highest-priority thread and does not lag).
  const std::vector<EstimatorStatus> after_timeout = statuses_in(c.f.r, 5.0 + vc.vision_timeout_s + 0.3, 7.0);
  ASSERT_GT(after_timeout.size(), 200U);
  const std::size_t inertial = count_status(after_timeout, EstimatorStatus::inertial_only);
  EXPECT_EQ(inertial, after_timeout.size()) << "dead reckoning after the vision timeout is inertial_only";
  EXPECT_GT(c.counters.inertial_only_published, 0U);
  const double back = seconds_to_tracking(c.f.r, 7.0);
  EXPECT_LT(back, 1.5);
  fault_table_row("camera: 2 s without frames (cam_gap=5-7)",
                  "inertial_only from the vision timeout (0.5 s) to the end of the gap; never lost; no reset; "
                  "tracking <= 1.5 s after; ATE < 0.3 m",
                  format("inertial_only %zu of %zu poses in 5.8-7 s; tracking after %.2f s; ", inertial,
                         after_timeout.size(), back) +
                      vi_measured(c.f, c.counters.resets));
}

TEST(VisualInertialCameraInputFaults, TruncatedAndWrongSizeImageFiles) {
  const fs::path dir = case_dir("vio_fw_vi_badpng");
  (void)simulate_into(dir, fault_sim_config("", 12.0));
  // Frames 60.. (3 s at 20 Hz): every 10th file truncated to half its bytes, the ones 5 later
  // replaced by an image of another size; the reader must count and skip them, the estimator go on.
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir / "mav0" / "cam0" / "data")) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  ASSERT_GT(files.size(), 200U);
  std::size_t truncated = 0, resized = 0;
  for (std::size_t k = 60; k + 5 < files.size(); k += 10) {
    const auto size = fs::file_size(files[k]);
    fs::resize_file(files[k], size / 2);
    ++truncated;
    ASSERT_TRUE(cv::imwrite(files[k + 5].string(), cv::Mat(120, 188, CV_8UC1, cv::Scalar(128))));
    ++resized;
  }
  // A file of garbage, not a PNG at all.
  std::ofstream(files[57], std::ios::binary | std::ios::trunc) << "not a png";
  const std::size_t bad = truncated + resized + 1;
  CameraCase c = replay_case(dir, "truncated / wrong-size frames");
  fs::remove_all(dir);
  expect_common(c, 0.3);
  EXPECT_EQ(c.f.camera.errors, bad) << "each bad file counted once: " << c.f.camera_error;
  EXPECT_FALSE(c.f.camera_error.empty());
  EXPECT_EQ(c.f.r.pipeline.frames_processed, c.f.dataset_frames - bad) << "bad files skipped, the rest delivered";
  const double tracking = status_share(c.f.r.publisher, EstimatorStatus::tracking);
  EXPECT_GT(tracking, 0.8);
  fault_table_row("camera: truncated, wrong-size and garbage image files (" + std::to_string(bad) + " of " +
                      std::to_string(files.size()) + ")",
                  "each counted (camera errors) and skipped, the rest delivered; never lost; no reset; tracking > 80 %; "
                  "ATE < 0.3 m",
                  format("camera errors %llu of %zu bad; frames processed %llu of %zu; ",
                         static_cast<unsigned long long>(c.f.camera.errors), bad,
                         static_cast<unsigned long long>(c.f.r.pipeline.frames_processed), c.f.dataset_frames) +
                      vi_measured(c.f, c.counters.resets));
}

TEST(VisualInertialCameraInputFaults, CameraImuTimeOffset20ms) {
  // Camera stamps 20 ms late (td = -20 ms; the calibration says 0). Without online offset
  // estimation the estimate degrades but must stay sane; with it (SmootherConfig::
  // estimate_time_offset) td must come out at -20 ms and the error near that of the same recording
  // without the offset, the reference. (On this corridor the offset costs little accuracy either
  // way: 0.022-0.029 m not estimated against 0.026-0.028 m without it, in runs here.)
  const CameraCase clean = run_camera_case("vio_fw_vi_offset0", "");
  const fs::path dir = case_dir("vio_fw_vi_offset20");
  simulate_into(dir, fault_sim_config("cam_time_offset_ms=20", 12.0));
  const CameraCase c = replay_case(dir, "cam_time_offset_ms=20, not estimated");
  const CameraCase online = replay_case(dir, "cam_time_offset_ms=20, estimated online", {},
                                        [](VisualInertialEstimatorConfig& vc) { vc.smoother.estimate_time_offset = true; });
  fs::remove_all(dir);
  expect_common(clean, 0.3);
  expect_common(c, 0.5);
  expect_common(online, 0.3);
  EXPECT_GT(status_share(c.f.r.publisher, EstimatorStatus::tracking), 0.7);
  EXPECT_GT(status_share(online.f.r.publisher, EstimatorStatus::tracking), 0.7);
  EXPECT_EQ(c.time_offset_ms, 0.0) << "not estimated: the calibration's";
  // A corridor drive excites td less than a handheld or flying camera would: within 3 sigma of the
  // truth, sigma below 3 ms, and moved most of the way from the calibration's 0.
  EXPECT_GT(online.time_offset_sigma_ms, 0.0);
  EXPECT_LT(online.time_offset_sigma_ms, 3.0);
  EXPECT_NEAR(online.time_offset_ms, -20.0, 3.0 * online.time_offset_sigma_ms);
  EXPECT_LT(online.time_offset_ms, -12.0);
  EXPECT_LT(online.f.r.ate_rmse_m, 1.3 * clean.f.r.ate_rmse_m + 0.01);
  std::printf("time offset: estimated %.2f ms (sigma %.2f) for -20 ms; ATE %.3f m online, %.3f m not estimated, "
              "%.3f m without the offset\n",
              online.time_offset_ms, online.time_offset_sigma_ms, online.f.r.ate_rmse_m, c.f.r.ate_rmse_m,
              clean.f.r.ate_rmse_m);
  fault_table_row("time: camera-IMU offset 20 ms, no online estimation (cam_time_offset_ms=20)",
                  "never lost; no reset; tracking > 70 %; ATE < 0.5 m",
                  format("ATE rmse %.3f m without the offset; ", clean.f.r.ate_rmse_m) + vi_measured(c.f, c.counters.resets));
  fault_table_row("time: camera-IMU offset 20 ms, estimated online (estimate_time_offset)",
                  "td within 3 sigma of -20 ms and below -12 ms, sigma < 3 ms; never lost; no reset; ATE < 1.3 x the run "
                  "without the offset + 1 cm",
                  format("td %.2f ms (sigma %.2f); ATE rmse %.3f m (not estimated %.3f m, without the offset %.3f m); ",
                         online.time_offset_ms, online.time_offset_sigma_ms, online.f.r.ate_rmse_m, c.f.r.ate_rmse_m,
                         clean.f.r.ate_rmse_m) +
                      vi_measured(online.f, online.counters.resets));
}

}  // namespace
}  // namespace vio::firmware
