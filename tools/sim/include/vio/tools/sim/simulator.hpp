#pragma once
// The simulation run: motion spline -> IMU + ground truth at the IMU rate, rendered camera frames at
// the camera rate, faults applied on the way out. Output goes to a DatasetSink: EurocDatasetSink
// (through drivers::EurocWriter) for vio-sim, MemoryDatasetSink for tests.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "vio/drivers/replay/euroc_rows.hpp"
#include "vio/drivers/replay/euroc_writer.hpp"
#include "vio/tools/sim/camera_renderer.hpp"
#include "vio/tools/sim/scene.hpp"
#include "vio/tools/sim/se3_spline.hpp"
#include "vio/tools/sim/simulation_config.hpp"
#include "vio/tools/sim/wheel_odometry.hpp"

namespace vio::tools {

class DatasetSink {
 public:
  virtual ~DatasetSink() = default;
  virtual void imu(const drivers::EurocImuRow& row) = 0;
  virtual void groundtruth(const drivers::EurocGroundTruthRow& row) = 0;
  virtual void image(std::size_t camera, int64_t t_ns, const cv::Mat& image) = 0;
};

class MemoryDatasetSink final : public DatasetSink {
 public:
  struct Frame {
    std::size_t camera;
    int64_t t_ns;
    cv::Mat image;
  };
  void imu(const drivers::EurocImuRow& row) override { imu_rows.push_back(row); }
  void groundtruth(const drivers::EurocGroundTruthRow& row) override { gt_rows.push_back(row); }
  void image(std::size_t camera, int64_t t_ns, const cv::Mat& img) override { frames.push_back({camera, t_ns, img.clone()}); }
  std::vector<drivers::EurocImuRow> imu_rows;
  std::vector<drivers::EurocGroundTruthRow> gt_rows;
  std::vector<Frame> frames;
};

// Writes through drivers::EurocWriter into <folder>/mav0 (sensor.yaml files carry the simulated
// calibration and noise parameters).
class EurocDatasetSink final : public DatasetSink {
 public:
  EurocDatasetSink(const std::filesystem::path& folder, const SimulationConfig& config);
  void imu(const drivers::EurocImuRow& row) override { writer_->write_imu(row); }
  void groundtruth(const drivers::EurocGroundTruthRow& row) override { writer_->write_groundtruth(row); }
  void image(std::size_t camera, int64_t t_ns, const cv::Mat& img) override { writer_->write_image(camera, t_ns, img); }
  void sync() { writer_->sync(); }

 private:
  std::unique_ptr<drivers::EurocWriter> writer_;
};

struct SimulationStats {
  std::size_t imu_rows = 0;
  std::size_t groundtruth_rows = 0;
  std::size_t frames_written = 0;   // images written, all cameras
  std::size_t frames_dropped = 0;   // camera instants dropped by the `drop` fault
  std::size_t frames_gap = 0;       // camera instants left out by the `cam_gap` fault
  std::size_t imu_dup_ts = 0;       // IMU rows written with the previous row's stamp (dup_ts)
  std::size_t imu_ooo_ts = 0;       // IMU rows written after the next row (ooo_ts)
  std::size_t imu_jump_ts = 0;      // IMU rows stamped kTimestampJumpNs ahead (jump_ts)
  std::size_t renders = 0;          // single-pose renders (sub-frames included), all cameras
  std::size_t rendered_frames = 0;  // frames produced by rendering (not frozen/black), all cameras
  // CPU seconds (single-threaded run) per stage, and the wall time of the whole run.
  double render_s = 0.0;            // time in CameraRenderer::accumulate
  double develop_s = 0.0;           // time in CameraRenderer::develop
  double output_s = 0.0;            // time in the sink (PNG encoding, CSV)
  double total_s = 0.0;
  double wall_s = 0.0;
};

class Simulator {
 public:
  // Builds the motion (trajectory file or profile), the scene and the renderers. Throws
  // std::invalid_argument / core::TrajectoryError with a message naming the bad input.
  explicit Simulator(SimulationConfig config);

  SimulationStats run(DatasetSink& sink);
  // The wheel odometry of this motion over [t_begin_ns, t_end_ns] (its own random stream: adding it
  // changes nothing else of the run). Throws std::invalid_argument on a bad config.
  std::vector<WheelOdometrySample> wheel_odometry(const WheelOdometryConfig& config) const;

  const SimulationConfig& config() const { return config_; }
  const Se3Spline& spline() const { return *spline_; }
  const Scene& scene() const { return scene_; }
  Scene& mutable_scene() { return scene_; }  // tests add markers before run()
  int64_t t_begin_ns() const { return t_begin_ns_; }
  int64_t t_end_ns() const { return t_end_ns_; }
  int64_t imu_period_ns() const { return imu_period_ns_; }
  int64_t camera_period_ns() const { return camera_period_ns_; }
  // Body-to-world pose and camera-to-world pose (T_w_c = T_w_i T_i_c) at t.
  Eigen::Isometry3d camera_pose(std::size_t camera, int64_t t_ns) const;
  CameraRenderer& renderer(std::size_t camera) { return *renderers_.at(camera); }
  // Global illumination gain g(t) of the image formation (before faults).
  double illumination_gain(int64_t t_ns) const;

 private:
  SimulationConfig config_;
  std::unique_ptr<Se3Spline> spline_;
  Scene scene_;
  std::vector<std::unique_ptr<CameraRenderer>> renderers_;
  int64_t t_begin_ns_ = 0, t_end_ns_ = 0, imu_period_ns_ = 0, camera_period_ns_ = 0;
};

}  // namespace vio::tools
