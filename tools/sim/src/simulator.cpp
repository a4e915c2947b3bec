#include "vio/tools/sim/simulator.hpp"

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cmath>
#include <numbers>
#include <optional>
#include <stdexcept>

#include "vio/core/camera/camera_model.hpp"
#include "vio/core/trajectory/trajectory_io.hpp"
#include "vio/tools/sim/gaussian_rng.hpp"
#include "vio/tools/sim/imu_synthesis.hpp"
#include "vio/tools/sim/motion_profile.hpp"

namespace vio::tools {
namespace {

// Independent random streams (see derive_seed).
constexpr uint64_t kStreamImu = 1, kStreamFaults = 2, kStreamScene = 3, kStreamProfile = 4, kStreamImage = 5;
// ooo_ts / jump_ts draws: a stream of their own, so that adding them changes no other random choice
// (image streams are kStreamImage + 16 k, never 6).
constexpr uint64_t kStreamTimestampFaults = 6;
constexpr uint64_t kStreamWheelOdometry = 7;  // wheel speeds (also never an image stream)
constexpr double kProfileDefaultDurationS = 60.0;
constexpr int64_t kProfileEpochNs = 1'000'000'000;  // profiles start at t = 1 s

// Stage timings are process CPU time (std::clock): the run is single-threaded, and CPU time stays
// meaningful on a loaded build machine where wall time does not.
struct Clock {
  using time_point = std::clock_t;
  static time_point now() { return std::clock(); }
};
double seconds_since(Clock::time_point t0) { return static_cast<double>(std::clock() - t0) / CLOCKS_PER_SEC; }

std::array<double, 16> row_major(const Eigen::Isometry3d& T) {
  std::array<double, 16> m{};
  const Eigen::Matrix4d M = T.matrix();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m[static_cast<std::size_t>(r * 4 + c)] = M(r, c);
  return m;
}

drivers::EurocCameraYaml camera_yaml(const core::CameraCalibration& c, double rate_hz) {
  drivers::EurocCameraYaml y;
  y.info = {c.width_px, c.height_px, rate_hz};
  y.comment = "vio-sim " + c.name + " (simulated)";
  y.T_B_S = row_major(c.T_i_c);
  y.intrinsics = {c.fx_px, c.fy_px, c.cx_px, c.cy_px};
  switch (c.model) {
    case core::CameraModelType::kPinhole: y.distortion_model = "radial-tangential"; break;
    case core::CameraModelType::kPinholeRadtan: y.distortion_model = "radial-tangential"; break;
    case core::CameraModelType::kPinholeEquidistant: y.distortion_model = "equidistant"; break;
  }
  y.distortion_coefficients.assign(c.distortion.begin(), c.distortion.end());
  return y;
}

}  // namespace

EurocDatasetSink::EurocDatasetSink(const std::filesystem::path& folder, const SimulationConfig& config) {
  drivers::EurocWriterLayout layout;
  layout.cameras.push_back(camera_yaml(config.cameras.at(0), config.camera_rate_hz));
  if (config.stereo) layout.cameras.push_back(camera_yaml(config.cameras.at(1), config.camera_rate_hz));
  layout.imu.info.rate_hz = config.imu.rate_hz;
  layout.imu.comment = "vio-sim IMU (simulated ADIS16448 noise model)";
  layout.imu.gyroscope_noise_density = config.imu.gyro_noise_density;
  layout.imu.gyroscope_random_walk = config.imu.gyro_random_walk;
  layout.imu.accelerometer_noise_density = config.imu.accel_noise_density;
  layout.imu.accelerometer_random_walk = config.imu.accel_random_walk;
  layout.groundtruth = true;
  drivers::EurocWriterOptions options;
  options.allow_unordered_timestamps = config.faults.has_timestamp_faults();  // faulty on purpose
  writer_ = drivers::EurocWriter::create(folder, layout, options);
}

Simulator::Simulator(SimulationConfig config) : config_(std::move(config)) {
  validate(config_);
  SceneLayout layout;
  std::vector<core::StampedPose> poses;
  double smoothing = config_.smoothing_half_window_s;
  if (config_.trajectory) {
    core::Trajectory traj = core::read_trajectory(*config_.trajectory);
    if (traj.size() < 2 || !traj.has_timestamps) {
      throw std::invalid_argument(config_.trajectory->string() + ": expected at least 2 timestamped poses");
    }
    poses = std::move(traj.poses);
  } else {
    const double duration = config_.duration_s > 0.0 ? config_.duration_s : kProfileDefaultDurationS;
    MotionProfile profile = make_motion_profile(config_.profile, duration, derive_seed(config_.seed, kStreamProfile));
    layout = profile.layout;
    poses = std::move(profile.poses);
    for (core::StampedPose& p : poses) p.t_ns += kProfileEpochNs;
    smoothing = 0.0;  // profiles are smooth by construction
  }
  if (config_.layout) layout = *config_.layout;
  spline_ = std::make_unique<Se3Spline>(Se3Spline::fit(poses, config_.knot_spacing_s, smoothing));

  imu_period_ns_ = static_cast<int64_t>(std::llround(1e9 / config_.imu.rate_hz));
  camera_period_ns_ = static_cast<int64_t>(std::llround(1e9 / config_.camera_rate_hz));
  // Leave room for the exposure window (and the spline's clamped end segments) at both ends.
  const auto guard_ns = static_cast<int64_t>(std::llround((config_.photometric.exposure_s + 2.0 * config_.knot_spacing_s) * 1e9));
  t_begin_ns_ = spline_->t_begin_ns() + guard_ns;
  t_end_ns_ = spline_->t_end_ns() - guard_ns;
  if (config_.duration_s > 0.0) {
    t_end_ns_ = std::min(t_end_ns_, t_begin_ns_ + static_cast<int64_t>(std::llround(config_.duration_s * 1e9)));
  }
  if (t_end_ns_ <= t_begin_ns_ + camera_period_ns_) {
    throw std::invalid_argument("simulation: the motion is too short (" +
                                std::to_string(static_cast<double>(t_end_ns_ - t_begin_ns_) * 1e-9) +
                                " s usable); expected at least one camera period");
  }
  // Scene around the camera path.
  std::vector<Eigen::Vector3d> path;
  for (int64_t t = t_begin_ns_; t <= t_end_ns_; t += 50'000'000) path.push_back(spline_->pose(t).translation());
  scene_ = build_scene(path, layout, derive_seed(config_.seed, kStreamScene));
  const std::size_t n_cams = config_.stereo ? 2 : 1;
  for (std::size_t c = 0; c < n_cams; ++c) {
    renderers_.push_back(std::make_unique<CameraRenderer>(config_.cameras[c], scene_, config_.photometric));
  }
}

Eigen::Isometry3d Simulator::camera_pose(std::size_t camera, int64_t t_ns) const {
  return spline_->pose(t_ns) * config_.cameras.at(camera).T_i_c;
}

double Simulator::illumination_gain(int64_t t_ns) const {
  const double s = static_cast<double>(t_ns - t_begin_ns_) * 1e-9;
  const double A = config_.photometric.illumination_amplitude, P = config_.photometric.illumination_period_s;
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  return 1.0 + A * std::sin(kTwoPi * s / P) + 0.4 * A * std::sin(kTwoPi * s / (0.37 * P) + 1.3);
}

SimulationStats Simulator::run(DatasetSink& sink) {
  const auto t_start = Clock::now();
  const auto wall_start = std::chrono::steady_clock::now();
  SimulationStats st;
  const FaultSpec& faults = config_.faults;
  GaussianRng fault_rng(derive_seed(config_.seed, kStreamFaults));
  auto rel_s = [this](int64_t t) { return static_cast<double>(t - t_begin_ns_) * 1e-9; };

  // --- IMU and ground truth -------------------------------------------------------------------
  ImuNoiseGenerator noise(config_.imu, derive_seed(config_.seed, kStreamImu), config_.initial_gyro_bias_rps,
                          config_.initial_accel_bias_mps2);
  GaussianRng stamp_rng(derive_seed(config_.seed, kStreamTimestampFaults));
  const auto imu_row_written = [&](int64_t t) { return t <= t_end_ns_ && !in_any(faults.imu_gap, rel_s(t)); };
  const auto write_imu = [&](const drivers::EurocImuRow& row) {
    const auto t_out = Clock::now();
    sink.imu(row);
    st.output_s += seconds_since(t_out);
    ++st.imu_rows;
  };
  int64_t last_imu_t = -1;
  int clean_rows_before = 0;  // rows written with their true stamp since the last timestamp fault
  std::optional<drivers::EurocImuRow> held;  // ooo_ts: written after the next row
  std::size_t imu_index = 0;
  double stuck_gyro_z_rps = 0.0;  // imu_stuck: the last live gyro z reading
  for (int64_t t = t_begin_ns_; t <= t_end_ns_; t += imu_period_ns_, ++imu_index) {
    const BodyState s = spline_->evaluate(t);
    drivers::EurocGroundTruthRow gt;
    gt.t_ns = t;
    gt.p_w_i_m = {s.p_w_i_m.x(), s.p_w_i_m.y(), s.p_w_i_m.z()};
    gt.q_w_i_xyzw = {s.q_w_i.x(), s.q_w_i.y(), s.q_w_i.z(), s.q_w_i.w()};
    gt.v_w_i_mps = {s.v_w_mps.x(), s.v_w_mps.y(), s.v_w_mps.z()};
    const Eigen::Vector3d bg = noise.gyro_bias(), ba = noise.accel_bias();
    gt.gyro_bias_rps = {bg.x(), bg.y(), bg.z()};
    gt.accel_bias_mps2 = {ba.x(), ba.y(), ba.z()};
    sink.groundtruth(gt);
    ++st.groundtruth_rows;

    ImuReading r = noise.corrupt(ideal_imu_reading(s));
    // One draw per row and fault whatever the spec, so that faults never shift other random choices.
    const bool dup = fault_rng.uniform() < faults.dup_ts;
    const bool ooo = stamp_rng.uniform() < faults.ooo_ts;
    const bool jump = stamp_rng.uniform() < faults.jump_ts;
    const double ts = rel_s(t);
    if (in_any(faults.imu_gap, ts)) continue;
    if (in_any(faults.imu_stuck, ts)) {
      r.gyro_rps.z() = stuck_gyro_z_rps;  // the reading before the range began, held
    } else {
      stuck_gyro_z_rps = r.gyro_rps.z();
    }
    if (in_any(faults.imu_saturate, ts)) {
      const double sign = (imu_index % 2 == 0) ? 1.0 : -1.0;
      r.gyro_rps = Eigen::Vector3d::Constant(sign * kGyroFullScaleRps);
      r.accel_mps2 = Eigen::Vector3d::Constant(-sign * kAccelFullScaleMps2);
    }
    for (int k = 0; k < 3; ++k) {  // the sensor cannot report beyond full scale
      r.gyro_rps[k] = std::clamp(r.gyro_rps[k], -kGyroFullScaleRps, kGyroFullScaleRps);
      r.accel_mps2[k] = std::clamp(r.accel_mps2[k], -kAccelFullScaleMps2, kAccelFullScaleMps2);
    }
    drivers::EurocImuRow row;
    row.t_ns = t;
    row.gyro_rps = {r.gyro_rps.x(), r.gyro_rps.y(), r.gyro_rps.z()};
    row.accel_mps2 = {r.accel_mps2.x(), r.accel_mps2.y(), r.accel_mps2.z()};
    // Timestamp faults only as isolated events (see fault_spec.hpp), so each is one reader event.
    const bool may_fault = !held && clean_rows_before >= 2 && imu_row_written(t + imu_period_ns_) &&
                           imu_row_written(t + 2 * imu_period_ns_);
    if (may_fault && dup && last_imu_t >= 0) {
      row.t_ns = last_imu_t;  // the stamp of the previous row: a true duplicate
      ++st.imu_dup_ts;
    } else if (may_fault && ooo) {
      held = row;
      ++st.imu_ooo_ts;
      clean_rows_before = 0;
      continue;
    } else if (may_fault && jump) {
      row.t_ns = t + kTimestampJumpNs;
      ++st.imu_jump_ts;
    }
    const bool faulty = row.t_ns != t;
    write_imu(row);
    last_imu_t = row.t_ns;
    if (held) {
      write_imu(*held);  // the row before, written after this one
      last_imu_t = held->t_ns;
      held.reset();
    }
    clean_rows_before = faulty ? 0 : clean_rows_before + 1;
  }
  if (held) write_imu(*held);

  // --- Cameras --------------------------------------------------------------------------------
  const std::size_t n_cams = renderers_.size();
  std::vector<std::vector<float>> radiance(n_cams);
  for (std::size_t c = 0; c < n_cams; ++c) radiance[c].resize(renderers_[c]->pixel_count());
  std::vector<cv::Mat> last_image(n_cams), image(n_cams);
  const core::CameraModel cam0_model(config_.cameras[0]);
  const double exposure_s = config_.photometric.exposure_s;
  const auto exposure_ns = static_cast<int64_t>(std::llround(exposure_s * 1e9));
  const auto max_jitter_ns = static_cast<int64_t>(std::llround(faults.jitter_ms * 1e6));
  const auto cam_offset_ns = static_cast<int64_t>(std::llround(faults.cam_time_offset_ms * 1e6));
  std::size_t frame = 0;
  for (int64_t t = t_begin_ns_; t <= t_end_ns_; t += camera_period_ns_, ++frame) {
    const double u_drop = fault_rng.uniform();
    const double u_jitter = fault_rng.uniform(-1.0, 1.0);
    if (u_drop < faults.drop) {
      ++st.frames_dropped;
      continue;
    }
    const double ts = rel_s(t);
    if (in_any(faults.cam_gap, ts)) {
      ++st.frames_gap;
      continue;
    }
    const bool black = in_any(faults.black, ts);
    const bool frozen = in_any(faults.freeze, ts) && !last_image[0].empty();
    double gain = illumination_gain(t);
    if (in_any(faults.dark, ts)) gain *= 0.05;
    if (in_any(faults.saturate, ts)) gain *= 20.0;
    // Motion blur: sub-frames along the spline over the exposure, as many as the image motion needs.
    int subframes = 1;
    if (config_.photometric.blur_max_subframes > 1 && exposure_s > 0.0) {
      const BodyState s = spline_->evaluate(t);
      const double motion_px = exposure_s * cam0_model.fx() * (s.omega_i_rps.norm() + s.v_w_mps.norm() / 2.0);
      subframes = std::clamp(static_cast<int>(std::ceil(motion_px / config_.photometric.blur_px_per_subframe)), 1,
                             config_.photometric.blur_max_subframes);
    }
    const int64_t t_stamp = t + static_cast<int64_t>(std::llround(u_jitter * static_cast<double>(max_jitter_ns))) +
                            cam_offset_ns;
    for (std::size_t c = 0; c < n_cams; ++c) {
      if (black) {
        image[c] = cv::Mat::zeros(renderers_[c]->height_px(), renderers_[c]->width_px(), CV_8UC1);
      } else if (frozen) {
        image[c] = last_image[c];
      } else {
        std::fill(radiance[c].begin(), radiance[c].end(), 0.0f);
        const auto t_r = Clock::now();
        for (int k = 0; k < subframes; ++k) {
          // Sub-frame k at the centre of its 1/n slice of [t - e/2, t + e/2].
          const int64_t tk = t - exposure_ns / 2 + (exposure_ns * (2 * k + 1)) / (2 * subframes);
          renderers_[c]->accumulate(camera_pose(c, subframes == 1 ? t : tk), 1.0f / static_cast<float>(subframes),
                                    radiance[c]);
          ++st.renders;
        }
        st.render_s += seconds_since(t_r);
        const auto t_d = Clock::now();
        cv::Mat img;
        renderers_[c]->develop(radiance[c], gain, derive_seed(config_.seed, kStreamImage + 16 * (frame * n_cams + c)), img);
        st.develop_s += seconds_since(t_d);
        image[c] = img;
        last_image[c] = img;
        ++st.rendered_frames;
      }
      const auto t_out = Clock::now();
      sink.image(c, t_stamp, image[c]);
      st.output_s += seconds_since(t_out);
      ++st.frames_written;
    }
  }
  st.total_s = seconds_since(t_start);
  st.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return st;
}

std::vector<WheelOdometrySample> Simulator::wheel_odometry(const WheelOdometryConfig& config) const {
  return synthesize_wheel_odometry(*spline_, t_begin_ns_, t_end_ns_, config, derive_seed(config_.seed, kStreamWheelOdometry));
}

}  // namespace vio::tools
