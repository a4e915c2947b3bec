// ImuPreintegrator on synthetic motion: closed-form deltas, interval-end interpolation, streaming
// across reset(), every residual Jacobian block and the bias Jacobians against central finite
// differences, and the covariance against Monte Carlo noise.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>
#include <vector>

#include <Eigen/Cholesky>

#include "euroc_imu_noise.hpp"
#include "vio/core/imu/imu_preintegrator.hpp"
#include "vio/core/imu/so3.hpp"

namespace vio::core {
namespace {

constexpr int64_t kSecNs = 1'000'000'000;

// Closed form of int_0^T Exp(W t) dt and int_0^T (T - t) Exp(W t) dt for W = [w]x.
void closed_form(const Eigen::Vector3d& w, double T, Eigen::Matrix3d& int_exp,
                 Eigen::Matrix3d& int2_exp) {
  const double n = w.norm();
  const Eigen::Matrix3d W = hat(w);
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  int_exp = T * I + (1.0 - std::cos(n * T)) / (n * n) * W +
            (T - std::sin(n * T) / n) / (n * n) * W * W;
  int2_exp = 0.5 * T * T * I + (T / (n * n) - std::sin(n * T) / (n * n * n)) * W +
             (0.5 * T * T / (n * n) - (1.0 - std::cos(n * T)) / (n * n * n * n)) * W * W;
}

struct ConstantMotionError {
  double rot = 0.0;
  double vel = 0.0;
  double pos = 0.0;
};

// Constant body rate w and specific force f, measured with biases; the interval ends fall between
// samples.
ConstantMotionError constant_motion_error(int64_t sample_period_ns) {
  const Eigen::Vector3d w(0.4, -0.7, 0.6);  // |w| = 1.0 rad/s
  const Eigen::Vector3d f(1.5, -0.8, 9.9);
  ImuBias bias;
  bias.gyro_rps = {0.01, -0.02, 0.03};
  bias.accel_mps2 = {0.1, 0.05, -0.2};
  const int64_t t0 = 1000 * kSecNs + 1'234'567;   // off-sample
  const int64_t t1 = t0 + kSecNs + 3'210'987;     // off-sample, ~1.003 s later
  ImuPreintegrator pre(test::euroc_imu_noise());
  pre.reset(t0, t1, bias);
  for (int64_t t = 1000 * kSecNs - sample_period_ns; t <= t1 + sample_period_ns;
       t += sample_period_ns) {
    pre.add({t, w + bias.gyro_rps, f + bias.accel_mps2});
  }
  EXPECT_TRUE(pre.complete());
  EXPECT_EQ(pre.t_covered_ns(), t1);
  const double T = static_cast<double>(t1 - t0) * 1e-9;
  Eigen::Matrix3d int_exp;
  Eigen::Matrix3d int2_exp;
  closed_form(w, T, int_exp, int2_exp);
  ConstantMotionError e;
  e.rot = so3_log(so3_exp(w * T).transpose() * pre.delta_R()).norm();
  e.vel = (pre.delta_v() - int_exp * f).norm();
  e.pos = (pre.delta_p() - int2_exp * f).norm();
  return e;
}

TEST(ImuPreintegrator, ConstantRateAndForceMatchClosedForm) {
  const ConstantMotionError e200 = constant_motion_error(5'000'000);
  const ConstantMotionError e1000 = constant_motion_error(1'000'000);
  EXPECT_LT(e200.rot, 1e-12);
  EXPECT_LT(e200.vel, 1e-4);  // trapezoid error T dt^2 |w|^2 |f| / 12 ~ 2e-5
  EXPECT_LT(e200.pos, 1e-4);
  // Second-order scheme: 5x smaller step -> ~25x smaller error.
  EXPECT_GT(e200.vel / e1000.vel, 15.0);
  EXPECT_GT(e200.pos / e1000.pos, 15.0);
  std::printf("closed form errors @200 Hz: rot %.2e rad, v %.2e m/s, p %.2e m; @1 kHz: v %.2e, p %.2e\n",
              e200.rot, e200.vel, e200.pos, e1000.vel, e1000.pos);
}

// Rate ramping linearly about a fixed axis: the midpoint rule and the boundary interpolation are
// both exact for a linear signal, so the rotation is exact for any interval ends.
TEST(ImuPreintegrator, BoundaryInterpolationExactForLinearRate) {
  const Eigen::Vector3d axis = Eigen::Vector3d(1.0, 1.0, -2.0).normalized();
  const double c0 = 0.3;
  const double c1 = 0.8;  // rad/s^2
  auto rate = [&](int64_t t) { return (c0 + c1 * static_cast<double>(t) * 1e-9) * axis; };
  const int64_t period = 5'000'000;
  for (int64_t t_start : {int64_t{100'000'000}, int64_t{101'700'000}}) {  // on-sample, off-sample
    const int64_t t_end = t_start + 612'345'678;
    ImuPreintegrator pre(test::euroc_imu_noise());
    pre.reset(t_start, t_end, ImuBias{});
    int integrated = 0;
    for (int64_t t = 0; t <= 2 * kSecNs; t += period) {
      const ImuFeedStatus s = pre.add({t, rate(t), Eigen::Vector3d(0.0, 0.0, 9.81)});
      if (s == ImuFeedStatus::kIntegrated || s == ImuFeedStatus::kCompleted) ++integrated;
      if (t == t_start) {
        EXPECT_EQ(s, ImuFeedStatus::kBeforeStart);
      }
    }
    ASSERT_TRUE(pre.complete());
    const double a = static_cast<double>(t_start) * 1e-9;
    const double b = static_cast<double>(t_end) * 1e-9;
    const double angle = c0 * (b - a) + 0.5 * c1 * (b * b - a * a);
    EXPECT_LT(so3_log(so3_exp(angle * axis).transpose() * pre.delta_R()).norm(), 1e-12);
    EXPECT_EQ(integrated, static_cast<int>((t_end - t_start) / period) + 1);
    EXPECT_EQ(pre.dt_s(), static_cast<double>(t_end - t_start) * 1e-9);
  }
}

std::vector<ImuMeasurement> random_motion(int64_t t0, int64_t t1, int64_t period, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<ImuMeasurement> out;
  Eigen::Vector3d w(0.3, -0.5, 0.8);
  Eigen::Vector3d f(0.5, 0.2, 9.8);
  for (int64_t t = t0; t <= t1; t += period) {
    w += 0.05 * Eigen::Vector3d(n(rng), n(rng), n(rng));
    f += 0.2 * Eigen::Vector3d(n(rng), n(rng), n(rng));
    out.push_back({t, w, f});
  }
  return out;
}

TEST(ImuPreintegrator, StreamingAcrossResetEqualsFreshInterval) {
  const std::vector<ImuMeasurement> ms = random_motion(0, 3 * kSecNs, 5'000'000, 3);
  const int64_t t1 = 1'002'500'000;  // between samples
  const int64_t t2 = 2'000'000'000;  // on a sample
  ImuBias b;
  b.gyro_rps = {0.01, 0.0, -0.01};
  ImuPreintegrator streaming(test::euroc_imu_noise());
  streaming.reset(0, t1, b);
  std::size_t k = 0;
  for (; k < ms.size() && !streaming.complete(); ++k) streaming.add(ms[k]);
  ASSERT_TRUE(streaming.complete());
  streaming.reset(t1, t2, b);
  for (; k < ms.size() && !streaming.complete(); ++k) streaming.add(ms[k]);
  ImuPreintegrator fresh(test::euroc_imu_noise());
  fresh.reset(t1, t2, b);
  for (const ImuMeasurement& m : ms) fresh.add(m);
  ASSERT_TRUE(streaming.complete());
  ASSERT_TRUE(fresh.complete());
  EXPECT_LT((streaming.delta_R() - fresh.delta_R()).norm(), 1e-15);
  EXPECT_LT((streaming.delta_v() - fresh.delta_v()).norm(), 1e-15);
  EXPECT_LT((streaming.delta_p() - fresh.delta_p()).norm(), 1e-15);
  EXPECT_LT((streaming.covariance() - fresh.covariance()).norm(), 1e-20);
  EXPECT_EQ(streaming.steps(), fresh.steps());
}

TEST(ImuPreintegrator, RejectsBadInputWithoutCorruptingState) {
  ImuPreintegrator pre(test::euroc_imu_noise());
  EXPECT_FALSE(pre.reset(10, 10, ImuBias{}));
  EXPECT_EQ(pre.add({5, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()}),
            ImuFeedStatus::kStartNotCovered);
  ASSERT_TRUE(pre.reset(100, 200, ImuBias{}));
  // Only sample 5 is remembered and it precedes t_start, so integration can go ahead.
  EXPECT_EQ(pre.add({150, Eigen::Vector3d(NAN, 0, 0), Eigen::Vector3d::Zero()}),
            ImuFeedStatus::kRejectedNonFinite);
  EXPECT_EQ(pre.add({150, Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 9.81)}),
            ImuFeedStatus::kIntegrated);
  EXPECT_EQ(pre.add({150, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()}),
            ImuFeedStatus::kRejectedTime);
  EXPECT_EQ(pre.add({120, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()}),
            ImuFeedStatus::kRejectedTime);
  EXPECT_EQ(pre.add({250, Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 9.81)}),
            ImuFeedStatus::kCompleted);
  EXPECT_EQ(pre.add({300, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()}),
            ImuFeedStatus::kAfterEnd);
  EXPECT_TRUE(pre.delta_v().allFinite());
  // A start that no sample precedes cannot be covered.
  ImuPreintegrator late(test::euroc_imu_noise());
  late.reset(100, 200, ImuBias{});
  EXPECT_EQ(late.add({150, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()}),
            ImuFeedStatus::kStartNotCovered);
  EXPECT_FALSE(late.complete());
  ImuNoise bad = test::euroc_imu_noise();
  bad.accel_noise_density = -1.0;
  EXPECT_THROW(ImuPreintegrator{bad}, std::invalid_argument);
}

// --- Jacobians -------------------------------------------------------------------------------

NavState boxplus(const NavState& x, const Vector9d& d) {
  NavState y = x;
  y.R_w_i = x.R_w_i * so3_exp(d.segment<3>(kRot));
  y.v_w = x.v_w + d.segment<3>(kVel);
  y.p_w = x.p_w + d.segment<3>(kPos);
  return y;
}

// Relative error of a block, or its absolute size when the analytic block is zero.
double block_error(const Eigen::MatrixXd& analytic, const Eigen::MatrixXd& numeric) {
  const double scale = analytic.norm();
  return scale > 1e-12 ? (analytic - numeric).norm() / scale : numeric.norm();
}

struct JacobianFixture {
  ImuPreintegrator pre{test::euroc_imu_noise()};
  NavState xi;
  NavState xj;
  ImuBias bias;
  JacobianFixture() {
    ImuBias lin;
    lin.gyro_rps = {0.002, -0.02, 0.07};
    lin.accel_mps2 = {-0.01, 0.1, 0.09};
    pre.reset(0, 700'000'000, lin);
    for (const ImuMeasurement& m : random_motion(0, kSecNs, 5'000'000, 11)) pre.add(m);
    xi.R_w_i = so3_exp(Eigen::Vector3d(0.3, -1.1, 2.0));
    xi.p_w = {1.0, -2.0, 0.5};
    xi.v_w = {0.4, 0.3, -0.2};
    xi.t_ns = 0;
    // x_j off the prediction so every residual component is non-zero.
    Vector9d off;
    off << 0.05, -0.08, 0.03, 0.2, -0.1, 0.15, 0.05, 0.02, -0.07;
    xj = boxplus(pre.predict(xi), off);
    bias = lin;
    bias.gyro_rps += Eigen::Vector3d(0.01, -0.005, 0.008);
    bias.accel_mps2 += Eigen::Vector3d(-0.05, 0.08, 0.03);
  }
};

TEST(ImuPreintegrator, ResidualJacobiansMatchCentralDifferences) {
  JacobianFixture f;
  ASSERT_TRUE(f.pre.complete());
  ImuResidualJacobians J;
  const Vector9d r0 = f.pre.residual(f.xi, f.xj, f.bias, &J);
  EXPECT_GT(r0.segment<3>(kRot).norm(), 1e-3);
  const double h = 1e-6;
  Matrix9d num_i;
  Matrix9d num_j;
  Matrix96d num_b;
  for (int k = 0; k < 9; ++k) {
    const Vector9d d = Vector9d::Unit(k) * h;
    num_i.col(k) = (f.pre.residual(boxplus(f.xi, d), f.xj, f.bias) -
                    f.pre.residual(boxplus(f.xi, -d), f.xj, f.bias)) / (2.0 * h);
    num_j.col(k) = (f.pre.residual(f.xi, boxplus(f.xj, d), f.bias) -
                    f.pre.residual(f.xi, boxplus(f.xj, -d), f.bias)) / (2.0 * h);
  }
  for (int k = 0; k < 6; ++k) {
    ImuBias bp = f.bias;
    ImuBias bm = f.bias;
    if (k < 3) {
      bp.gyro_rps[k] += h;
      bm.gyro_rps[k] -= h;
    } else {
      bp.accel_mps2[k - 3] += h;
      bm.accel_mps2[k - 3] -= h;
    }
    num_b.col(k) = (f.pre.residual(f.xi, f.xj, bp) - f.pre.residual(f.xi, f.xj, bm)) / (2.0 * h);
  }
  const char* names[] = {"R", "v", "p"};
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      EXPECT_LT(block_error(J.d_state_i.block<3, 3>(3 * r, 3 * c), num_i.block<3, 3>(3 * r, 3 * c)), 1e-5)
          << "d r_" << names[r] << " / d " << names[c] << "_i";
      EXPECT_LT(block_error(J.d_state_j.block<3, 3>(3 * r, 3 * c), num_j.block<3, 3>(3 * r, 3 * c)), 1e-5)
          << "d r_" << names[r] << " / d " << names[c] << "_j";
    }
    for (int c = 0; c < 2; ++c) {
      EXPECT_LT(block_error(J.d_bias.block<3, 3>(3 * r, 3 * c), num_b.block<3, 3>(3 * r, 3 * c)), 1e-5)
          << "d r_" << names[r] << " / d " << (c == 0 ? "bg" : "ba");
    }
  }
}

// The stored bias Jacobians are the derivatives of the preintegrated deltas: re-integrating with a
// perturbed linearisation bias must agree with them.
TEST(ImuPreintegrator, BiasJacobiansMatchReintegration) {
  const std::vector<ImuMeasurement> ms = random_motion(0, kSecNs, 5'000'000, 5);
  ImuBias b0;
  b0.gyro_rps = {0.01, 0.02, -0.03};
  b0.accel_mps2 = {0.1, -0.1, 0.05};
  auto integrate = [&](const ImuBias& b) {
    ImuPreintegrator p(test::euroc_imu_noise());
    p.reset(12'345'678, 912'345'678, b);
    for (const ImuMeasurement& m : ms) p.add(m);
    EXPECT_TRUE(p.complete());
    return p;
  };
  const ImuPreintegrator base = integrate(b0);
  const double h = 1e-5;
  Matrix96d num;
  for (int k = 0; k < 6; ++k) {
    ImuBias bp = b0;
    ImuBias bm = b0;
    if (k < 3) {
      bp.gyro_rps[k] += h;
      bm.gyro_rps[k] -= h;
    } else {
      bp.accel_mps2[k - 3] += h;
      bm.accel_mps2[k - 3] -= h;
    }
    const ImuPreintegrator pp = integrate(bp);
    const ImuPreintegrator pm = integrate(bm);
    num.block<3, 1>(kRot, k) = (so3_log(base.delta_R().transpose() * pp.delta_R()) -
                                so3_log(base.delta_R().transpose() * pm.delta_R())) / (2.0 * h);
    num.block<3, 1>(kVel, k) = (pp.delta_v() - pm.delta_v()) / (2.0 * h);
    num.block<3, 1>(kPos, k) = (pp.delta_p() - pm.delta_p()) / (2.0 * h);
  }
  const Matrix96d& J = base.bias_jacobian();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 2; ++c) {
      EXPECT_LT(block_error(J.block<3, 3>(3 * r, 3 * c), num.block<3, 3>(3 * r, 3 * c)), 1e-5)
          << "block " << r << "," << c;
    }
  }
  // First-order correction (eq. 44) vs re-integration: the error is second order in the bias
  // change, (|dbg| T)^2 ~ 4e-5 rad here, and shrinks ~4x when the change is halved.
  auto correction_error = [&](double scale) {
    ImuBias b1 = b0;
    b1.gyro_rps += scale * Eigen::Vector3d(0.005, -0.003, 0.004);
    b1.accel_mps2 += scale * Eigen::Vector3d(0.02, 0.03, -0.01);
    const ImuPreintegrator exact = integrate(b1);
    return Eigen::Vector3d(so3_log(exact.delta_R().transpose() * base.delta_R(b1)).norm(),
                           (exact.delta_v() - base.delta_v(b1)).norm(),
                           (exact.delta_p() - base.delta_p(b1)).norm());
  };
  const Eigen::Vector3d e1 = correction_error(1.0);
  const Eigen::Vector3d e_half = correction_error(0.5);
  std::printf("first-order bias correction error (R, v, p): %.2e %.2e %.2e; halved: %.2e %.2e %.2e\n",
              e1[0], e1[1], e1[2], e_half[0], e_half[1], e_half[2]);
  EXPECT_LT(e1[0], 1e-5);
  EXPECT_LT(e1[1], 1e-4);
  EXPECT_LT(e1[2], 1e-4);
  for (int k = 0; k < 3; ++k) {
    EXPECT_GT(e1[k] / e_half[k], 3.0) << k;
  }
}

// Monte Carlo: white noise of density sigma sampled at the IMU rate (discrete sigma / sqrt(dt)), the
// residual of the true states under the propagated covariance must be chi^2 with 9 DoF.
TEST(ImuPreintegrator, CovarianceMatchesMonteCarlo) {
  const ImuNoise noise = test::euroc_imu_noise();
  const int64_t period = 5'000'000;
  const double dt = 5e-3;
  const std::vector<ImuMeasurement> truth = random_motion(0, kSecNs, period, 17);
  ImuPreintegrator clean(noise);
  clean.reset(0, kSecNs, ImuBias{});
  for (const ImuMeasurement& m : truth) clean.add(m);
  ASSERT_TRUE(clean.complete());
  NavState xi;
  const NavState xj = clean.predict(xi);  // the noise-free motion defines the true x_j

  std::mt19937 rng(99);
  std::normal_distribution<double> n(0.0, 1.0);
  const double sg = noise.gyro_noise_density / std::sqrt(dt);
  const double sa = noise.accel_noise_density / std::sqrt(dt);
  const int trials = 1000;
  double chi2_sum = 0.0;
  double chi2_rot_sum = 0.0;
  for (int t = 0; t < trials; ++t) {
    ImuPreintegrator noisy(noise);
    noisy.reset(0, kSecNs, ImuBias{});
    for (const ImuMeasurement& m : truth) {
      ImuMeasurement z = m;
      z.gyro_rps += sg * Eigen::Vector3d(n(rng), n(rng), n(rng));
      z.accel_mps2 += sa * Eigen::Vector3d(n(rng), n(rng), n(rng));
      noisy.add(z);
    }
    const Vector9d r = noisy.residual(xi, xj, ImuBias{});
    chi2_sum += r.dot(noisy.covariance().ldlt().solve(r));
    const Eigen::Vector3d rr = r.segment<3>(kRot);
    chi2_rot_sum += rr.dot(noisy.covariance().block<3, 3>(0, 0).ldlt().solve(rr));
  }
  const double mean_chi2 = chi2_sum / trials;
  const double mean_chi2_rot = chi2_rot_sum / trials;
  std::printf("Monte Carlo mean chi^2: %.3f (9 DoF), rotation %.3f (3 DoF)\n", mean_chi2,
              mean_chi2_rot);
  // Mean of 1000 chi^2_9 draws: sd 0.13; the band is ~7 sd wide and fails for a covariance off by
  // more than ~10 %.
  EXPECT_NEAR(mean_chi2, 9.0, 0.9);
  EXPECT_NEAR(mean_chi2_rot, 3.0, 0.35);
}

}  // namespace
}  // namespace vio::core
