#pragma once
// Up-to-scale structure from motion over the first frames of a moving start, with the camera
// rotations known from the gyro (R_c0_ck, integrated between the frames), so that everything else is
// linear:
//   * translation direction of a reference pair (0, L): each correspondence's bearings f0 (in c0) and
//     g = R_c0_cL fL span a plane through both camera centres (coplanarity / epipolar constraint with
//     known rotation, Hartley & Zisserman eq. 9.1 with E = [t]x R), so t . (f0 x g) = 0; two
//     correspondences give t = n1 x n2 (a 2-point RANSAC), the inliers' least squares t is the
//     smallest eigenvector of sum n n^T;
//   * landmarks by the midpoint of the two rays (H&Z 12.5), depths positive;
//   * every other camera centre p_c0_ck from the landmarks it sees: the ray constraint
//     [b]x (X - p) = 0 with b = R_c0_ck f is linear in p (a known-rotation PnP);
//   * one round of multi-view re-triangulation and re-solved centres.
// The scale is fixed by |p_c0_cL| = 1; VisualInertialAlignment recovers the metric scale.
//
// This is the SfM step of VINS-Mono's initialisation (Qin et al., T-RO 2018, section V-A) with the
// gyro's rotations instead of a five-point essential matrix: a MEMS gyro's bias error over the one
// or two seconds of the window is a fraction of a degree, and the whole problem stays linear and
// allocation-free. All storage is sized in the constructor; add_frame() and solve() allocate nothing.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

namespace vio::core {

struct SfmObservation {
  uint64_t id = 0;
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();  // undistorted normalised coordinates, z = 1
};

struct RotationAidedSfmConfig {
  int max_frames = 16;                 // at most kAlignmentMaxFrames
  int max_features = 256;              // per frame; more are ignored
  int min_common_features = 20;        // of the reference pair
  double min_parallax_rad = 0.03;      // median rotation-compensated ray angle of the reference pair
  double inlier_threshold_rad = 3e-3;  // about 1.4 px at a 460 px focal length
  int ransac_iterations = 64;
  int min_landmarks_per_frame = 8;     // to place a camera
  double max_rms_rad = 5e-3;           // angular reprojection RMS of the solution
};

enum class SfmFailure {
  kNone,
  kTooFewFrames,
  kTooFewCommonFeatures,
  kInsufficientParallax,
  kTranslationDegenerate,
  kFrameNotPlaced,
  kReprojectionTooLarge,
};
const char* to_string(SfmFailure f);

struct SfmSolution {
  bool ok = false;
  SfmFailure failure = SfmFailure::kTooFewFrames;
  int reference_frame = 0;   // L: |p_c0_cL| = 1
  int landmarks = 0;         // triangulated and used
  double median_parallax_rad = 0.0;
  double rms_rad = 0.0;      // angular reprojection error over every observation of the landmarks
};

class RotationAidedSfm {
 public:
  // Throws std::invalid_argument on non-positive sizes or thresholds.
  explicit RotationAidedSfm(const RotationAidedSfmConfig& config);

  void clear() { frames_ = 0; }
  // Appends a frame (false when full). R_c0_ck: its camera's rotation w.r.t. the first frame's.
  bool add_frame(const Eigen::Matrix3d& R_c0_ck, std::span<const SfmObservation> observations);
  // Forgets the oldest frame; the others' rotations are re-expressed w.r.t. the new first one.
  void drop_oldest();
  int frames() const { return frames_; }
  int max_frames() const { return config_.max_frames; }

  SfmSolution solve();
  // After a successful solve(): camera centre of frame k in c0, |p_c0_cL| = 1.
  const Eigen::Vector3d& position(int k) const { return frame(k).p_c0_c; }
  const Eigen::Matrix3d& rotation(int k) const { return frame(k).R_c0_c; }

 private:
  struct Frame {
    Eigen::Matrix3d R_c0_c = Eigen::Matrix3d::Identity();
    Eigen::Vector3d p_c0_c = Eigen::Vector3d::Zero();
    int count = 0;  // observations, sorted by id in obs_[k * max_features ...]
  };
  struct Landmark {
    uint64_t id = 0;
    Eigen::Vector3d X_c0 = Eigen::Vector3d::Zero();
    bool valid = false;
  };
  Frame& frame(int k) { return frames_store_[static_cast<std::size_t>(k)]; }
  const Frame& frame(int k) const { return frames_store_[static_cast<std::size_t>(k)]; }
  const SfmObservation* observations(int k) const {
    return obs_.data() + static_cast<std::size_t>(k) * static_cast<std::size_t>(config_.max_features);
  }
  // Unit bearing of feature id in frame k, rotated into c0's orientation; false when not seen.
  bool bearing_c0(int k, uint64_t id, Eigen::Vector3d& b) const;
  int common_features(int a, int b, double* median_parallax_rad);
  bool translation_direction(int L, Eigen::Vector3d& t);
  template <class F>
  void for_each_reference_ray(int L, const Eigen::Vector3d& t, F&& f) const;
  bool place_frame(int k);
  void triangulate_all();
  double rms_rad() const;

  RotationAidedSfmConfig config_;
  int frames_ = 0;
  std::vector<Frame> frames_store_;
  std::vector<SfmObservation> obs_;
  std::vector<Landmark> landmarks_;
  int landmark_count_ = 0;
  std::vector<Eigen::Vector3d> normals_;  // coplanarity normals of the reference pair
  std::vector<Eigen::Vector3d> first_rays_;  // and their rays from frame 0 (c0 orientation)
  std::vector<double> scratch_;
};

}  // namespace vio::core
