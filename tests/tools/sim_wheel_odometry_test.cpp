// Wheel odometry of the simulated ground robot (tools/sim/wheel_odometry.hpp): dead reckoning with the
// noise-free speeds along the true heading retraces the ground truth, the yaw rate integrates to the
// true heading change, the noise and the scale error are what was asked for, and the candump log
// decodes (vio_can.h, as the firmware's receiver does) to the same samples.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "vio/tools/sim/motion_profile.hpp"
#include "vio/tools/sim/se3_spline.hpp"
#include "vio/tools/sim/simulator.hpp"
#include "vio/tools/sim/wheel_odometry.hpp"
#include "vio_can.h"

namespace vio::tools {
namespace {

Se3Spline corridor_spline(double duration_s) {
  const MotionProfile m = make_motion_profile("corridor", duration_s, 3);
  return Se3Spline::fit(m.poses, 0.05, 0.0);
}

TEST(SimWheelOdometry, NoiseFreeSpeedsRetraceTheCorridor) {
  const Se3Spline s = corridor_spline(40.0);
  WheelOdometryConfig c;
  c.speed_noise_mps = 0.0;
  c.yaw_rate_noise_rps = 0.0;
  const int64_t t0 = s.t_begin_ns() + 100'000'000, t1 = s.t_end_ns() - 100'000'000;
  const auto w = synthesize_wheel_odometry(s, t0, t1, c, 1);
  ASSERT_GT(w.size(), 1500U);  // 50 Hz over ~40 s
  // Dead reckoning along the true heading (midpoint rule), against the true position.
  Eigen::Vector3d p = s.evaluate(w.front().t_ns).p_w_i_m;
  double yaw_rate_integral = 0.0, distance = 0.0, max_speed = 0.0;
  for (std::size_t k = 1; k < w.size(); ++k) {
    const double dt = static_cast<double>(w[k].t_ns - w[k - 1].t_ns) * 1e-9;
    const BodyState a = s.evaluate(w[k - 1].t_ns), b = s.evaluate(w[k].t_ns);
    const Eigen::Vector3d fa = a.q_w_i * c.forward_i, fb = b.q_w_i * c.forward_i;
    p += 0.5 * dt * (w[k - 1].speed_mps * fa + w[k].speed_mps * fb);
    distance += 0.5 * dt * (std::abs(w[k - 1].speed_mps) + std::abs(w[k].speed_mps));
    yaw_rate_integral += 0.5 * dt * (w[k - 1].yaw_rate_rps + w[k].yaw_rate_rps);
    max_speed = std::max(max_speed, w[k].speed_mps);
  }
  const BodyState first = s.evaluate(w.front().t_ns), last = s.evaluate(w.back().t_ns);
  EXPECT_GT(distance, 15.0);
  EXPECT_NEAR(max_speed, 0.8, 0.05);  // the corridor's cruise speed
  EXPECT_LT((p - last.p_w_i_m).norm(), 0.01 * distance) << "dead-reckoned " << p.transpose() << " truth "
                                                          << last.p_w_i_m.transpose();
  // Heading of the forward axis in the world's horizontal plane (gravity along -z).
  const auto heading = [&](const BodyState& st) {
    const Eigen::Vector3d f = st.q_w_i * c.forward_i;
    return std::atan2(f.y(), f.x());
  };
  double true_change = heading(last) - heading(first);
  // The integral is unwrapped, the headings are not: compare modulo 2 pi.
  const double diff = std::remainder(yaw_rate_integral - true_change, 2.0 * M_PI);
  EXPECT_LT(std::abs(diff), 0.02) << "yaw-rate integral " << yaw_rate_integral << " rad";
  EXPECT_GT(std::abs(yaw_rate_integral), 1.0);  // the corridor turns at its corners
}

TEST(SimWheelOdometry, NoiseAndScaleAreWhatWasAsked) {
  const Se3Spline s = corridor_spline(30.0);
  WheelOdometryConfig clean;
  clean.speed_noise_mps = 0.0;
  clean.yaw_rate_noise_rps = 0.0;
  WheelOdometryConfig noisy = clean;
  noisy.speed_noise_mps = 0.02;
  noisy.yaw_rate_noise_rps = 0.005;
  noisy.scale = 1.1;
  const int64_t t0 = s.t_begin_ns() + 100'000'000, t1 = s.t_end_ns() - 100'000'000;
  const auto a = synthesize_wheel_odometry(s, t0, t1, clean, 7);
  const auto b = synthesize_wheel_odometry(s, t0, t1, noisy, 7);
  ASSERT_EQ(a.size(), b.size());
  double sq_speed = 0.0, sq_yaw = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    ASSERT_EQ(a[k].t_ns, b[k].t_ns);
    const double e = b[k].speed_mps - 1.1 * a[k].speed_mps, f = b[k].yaw_rate_rps - a[k].yaw_rate_rps;
    sq_speed += e * e;
    sq_yaw += f * f;
  }
  const double n = static_cast<double>(a.size());
  EXPECT_NEAR(std::sqrt(sq_speed / n), 0.02, 0.002);
  EXPECT_NEAR(std::sqrt(sq_yaw / n), 0.005, 0.0005);
}

TEST(SimWheelOdometry, CandumpLogDecodesToTheSamples) {
  SimulationConfig config = default_simulation_config();
  config.duration_s = 5.0;
  for (auto& cam : config.cameras) cam = downscaled_camera(cam, 8);
  const Simulator sim(config);
  WheelOdometryConfig c;
  const auto w = sim.wheel_odometry(c);
  ASSERT_GT(w.size(), 200U);
  EXPECT_GE(w.front().t_ns, sim.t_begin_ns());
  EXPECT_LE(w.back().t_ns, sim.t_end_ns());
  const std::filesystem::path file = std::filesystem::temp_directory_path() / "vio_sim_wheel_test.log";
  write_wheel_speed_candump(file, w, c);
  std::ifstream in(file);
  std::string line;
  std::size_t k = 0;
  while (std::getline(in, line)) {
    ASSERT_LT(k, w.size());
    long long sec = 0, usec = 0;
    unsigned id = 0;
    char iface[16] = {};
    char hex[17] = {};
    ASSERT_EQ(std::sscanf(line.c_str(), "(%lld.%6lld) %15s %3X#%16s", &sec, &usec, iface, &id, hex), 5) << line;
    EXPECT_EQ(std::string(iface), "can0");
    EXPECT_EQ(id, 0x322U);
    EXPECT_EQ(sec * 1'000'000 + usec, w[k].t_ns / 1000);
    uint8_t data[8];
    for (int b = 0; b < 8; ++b) data[b] = static_cast<uint8_t>(std::stoul(std::string(hex + 2 * b, 2), nullptr, 16));
    vio_can_wheel_speed d{};
    vio_can_wheel_speed_decode(data, &d);
    EXPECT_NEAR(d.speed_mps, w[k].speed_mps, 0.0005 + 1e-9);
    EXPECT_NEAR(d.yaw_rate_rps, w[k].yaw_rate_rps, 0.00005 + 1e-9);
    EXPECT_EQ(d.counter, static_cast<uint8_t>(k));
    ++k;
  }
  EXPECT_EQ(k, w.size());
  std::filesystem::remove(file);
}

TEST(SimWheelOdometry, RejectsBadConfiguration) {
  const Se3Spline s = corridor_spline(5.0);
  const int64_t t0 = s.t_begin_ns() + 100'000'000, t1 = t0 + 1'000'000'000;
  WheelOdometryConfig c;
  c.rate_hz = 0.0;
  EXPECT_THROW(synthesize_wheel_odometry(s, t0, t1, c, 1), std::invalid_argument);
  c = {};
  c.speed_noise_mps = -1.0;
  EXPECT_THROW(synthesize_wheel_odometry(s, t0, t1, c, 1), std::invalid_argument);
  c = {};
  c.up_i = c.forward_i;
  EXPECT_THROW(synthesize_wheel_odometry(s, t0, t1, c, 1), std::invalid_argument);
  c = {};
  EXPECT_THROW(write_wheel_speed_candump("/nonexistent-folder/w.log", {}, c), std::runtime_error);
}

}  // namespace
}  // namespace vio::tools
