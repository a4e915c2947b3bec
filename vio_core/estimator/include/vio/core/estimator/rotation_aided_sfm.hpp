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
//   * one round of multi-view re-triangulation and re-solved centres;
//   * refine_gyro_bias(), on request after a successful solve(): the given rotations are the gyro's,
//     integrated about a bias, and each frame's rotation moves with a bias change db to first order
//     as R_k Exp(J_k db) (J_k from set_given_rotation(); Forster et al. 2017 eq. 44). A bundle
//     adjustment of db (3 unknowns shared by every frame), the camera centres but the first and the
//     landmarks, on angular residuals e = b x (X - p) / |X - p| (|e| = sine of the ray angle) with a
//     Huber loss at the inlier threshold; Levenberg-Marquardt on the normal equations after the
//     Schur complement of the landmarks' 3x3 blocks (Triggs et al. 2000, section 6.1). The images
//     measure the bias this way, as VINS-Mono's initialisation does (section V-B1), without giving
//     each frame its own rotation: over a window of a second or two a free rotation trades against a
//     sideways translation (the bas-relief ambiguity; measured: a 4.6 deg drift only came back to
//     2.9 deg at the noise floor), a drift shared by all frames through J_k does not.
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
  // Bundle-adjustment iterations of refine_gyro_bias().
  int refinement_iterations = 8;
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

struct SfmBiasRefinement {
  bool ok = false;
  Eigen::Vector3d bias_change = Eigen::Vector3d::Zero();  // db, in the units J_k maps from
  // Its covariance at the solution: the reduced system's inverse, db block, times the residual's
  // variance per component (rms^2 / 2: each residual is a 2-dof angle).
  Eigen::Matrix3d bias_covariance = Eigen::Matrix3d::Zero();
  double rms_before_rad = 0.0;
  double rms_rad = 0.0;
  int iterations = 0;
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
  // Replaces the rotation given for frame k (e.g. the gyro's, integrated again with a better bias)
  // and its first-order change with a bias change db: R_c0_ck Exp(J_bias db). Frame 0's J is zero.
  void set_given_rotation(int k, const Eigen::Matrix3d& R_c0_ck, const Eigen::Matrix3d& J_bias) {
    frame(k).R_c0_c_given = R_c0_ck;
    frame(k).J_bias = J_bias;
  }
  int frames() const { return frames_; }
  int max_frames() const { return config_.max_frames; }

  SfmSolution solve();
  // After a successful solve(): the bias bundle adjustment above. The rotations become R_k Exp(J_k db)
  // and the solution's |p_L| = 1 is restored. Not ok (solution unchanged) when no step lowered the cost.
  SfmBiasRefinement refine_gyro_bias();
  // After a successful solve(): camera centre of frame k in c0, |p_c0_cL| = 1, and its rotation
  // (after refine_gyro_bias() the given one turned by J_k db).
  const Eigen::Vector3d& position(int k) const { return frame(k).p_c0_c; }
  const Eigen::Matrix3d& rotation(int k) const { return frame(k).R_c0_c; }

 private:
  struct Frame {
    Eigen::Matrix3d R_c0_c = Eigen::Matrix3d::Identity();
    Eigen::Matrix3d R_c0_c_given = Eigen::Matrix3d::Identity();  // as added (the gyro's)
    Eigen::Matrix3d J_bias = Eigen::Matrix3d::Zero();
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
  // The bias bundle adjustment (see the header comment); returns false when no step was taken.
  bool bundle_adjust(int iterations, SfmBiasRefinement& r);
  double ba_cost() const;
  // Landmark l's residuals in every frame that sees it: f(frame, e, de/db, de/dX), de/dp = -de/dX.
  template <class F>
  void for_each_residual(int l, F&& f) const;
  // One linearisation: the reduced system of [p_1 .. p_{K-1}, db] (into H_, b_) ...
  void ba_build(double lambda);
  // ... and, with its solution in dx_, the landmarks' steps.
  void ba_landmark_steps(double lambda);
  void set_rotations_from_bias(const Eigen::Vector3d& db);
  double rms_rad() const;

  RotationAidedSfmConfig config_;
  int frames_ = 0;
  int reference_ = -1;  // L of the last successful solve()
  std::vector<Frame> frames_store_;
  std::vector<SfmObservation> obs_;
  std::vector<Landmark> landmarks_;
  int landmark_count_ = 0;
  std::vector<Eigen::Vector3d> normals_;  // coplanarity normals of the reference pair
  std::vector<Eigen::Vector3d> first_rays_;  // and their rays from frame 0 (c0 orientation)
  std::vector<double> scratch_;
  // Bundle adjustment storage: the reduced 3F system, the step, its landmark part, backups.
  Eigen::MatrixXd H_;
  Eigen::VectorXd b_, dx_;
  std::vector<Eigen::Vector3d> dX_, X_backup_, p_backup_;
  std::vector<Eigen::Matrix3d> W_;  // one landmark's blocks J^T J_X: [db, p_k of each frame seeing it]
  std::vector<int> W_index_;
};

}  // namespace vio::core
