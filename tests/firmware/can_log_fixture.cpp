// can_log_fixture <out_dir>: writes the logs the CAN consumer tests read.
//   can_fixture.log           default rates (pose group every epoch, Velocity/AngularRate every 4th)
//   can_fixture_fd.log        the same poses as VIO_PoseFD frames only
//   can_fixture_expected.tum  the input poses (TUM: t_s x y z qx qy qz qw, full precision)
// 2000 epochs at 200 Hz of a robot driving circles (yaw through +-180 deg, where w = 0) with a
// little roll and pitch, its time stamps crossing the 2^40 us wrap of VIO_State.TimestampUs.
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <numbers>
#include <string>

#include "vio/firmware/candump_log_writer.hpp"
#include "vio/firmware/pose_can_encoder.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s <out_dir>\n", argv[0]);
    return 2;
  }
  try {
    using namespace vio::firmware;
    const std::filesystem::path dir(argv[1]);
    std::filesystem::create_directories(dir);
    CandumpLogWriter classic_log((dir / "can_fixture.log").string());
    CandumpLogWriter fd_log((dir / "can_fixture_fd.log").string());
    std::FILE* tum = std::fopen((dir / "can_fixture_expected.tum").string().c_str(), "w");
    if (tum == nullptr) throw std::runtime_error("cannot create the expected TUM file in " + dir.string());
    PoseCanEncoder classic(PoseCanConfig{});
    PoseCanConfig fd_cfg;
    fd_cfg.classic_divider = {0, 0, 0, 0, 0, 0, 0};
    fd_cfg.fd_divider = 1;
    PoseCanEncoder fd(fd_cfg);
    const std::int64_t t0_ns = ((std::int64_t{1} << 40) - 3'000'000) * 1000;  // 3 s before the wrap
    std::array<vio::hal::CanFrame, PoseCanEncoder::max_frames_per_epoch> frames;
    for (int e = 0; e < 2000; ++e) {
      const double t = 0.005 * e;
      const double yaw = 1.3 * t;  // rad; 10 s: two full turns
      const double roll = 0.05 * std::sin(2.0 * t), pitch = 0.03 * std::cos(3.0 * t);
      // q = q_z(yaw) q_y(pitch) q_x(roll), Hamilton.
      const double cy = std::cos(yaw / 2), sy = std::sin(yaw / 2), cp = std::cos(pitch / 2),
                   sp = std::sin(pitch / 2), cr = std::cos(roll / 2), sr = std::sin(roll / 2);
      CanPose p;
      p.t_ns = t0_ns + 5'000'000LL * e + 1234;
      p.q_w_i = {sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy,
                 cr * cp * cy + sr * sp * sy};
      p.p_w_i = {8.0 * std::cos(1.3 * t) - 100.0, 8.0 * std::sin(1.3 * t) + 0.0004 * e, 0.3 + 0.1 * std::sin(t)};
      p.v_w_mps = {-10.4 * std::sin(1.3 * t), 10.4 * std::cos(1.3 * t), 0.1 * std::cos(t)};
      p.omega_i_rps = {0.1 * std::cos(2.0 * t), -0.09 * std::sin(3.0 * t), 1.3};
      p.position_sigma_m = 0.02 + 0.001 * t;
      p.yaw_sigma_rad = 0.01;
      p.roll_pitch_sigma_rad = 0.002;
      p.status = VioStatus::tracking;
      p.tracked_features = 150;
      p.inliers = 110;
      std::size_t n = classic.encode(p, frames);
      for (std::size_t k = 0; k < n; ++k) {
        if (!classic_log.write(frames[k], p.t_ns + 20'000 * static_cast<std::int64_t>(k))) throw std::runtime_error("write failed");
      }
      n = fd.encode(p, frames);
      for (std::size_t k = 0; k < n; ++k) {
        if (!fd_log.write(frames[k], p.t_ns + 20'000)) throw std::runtime_error("write failed");
      }
      std::fprintf(tum, "%.9f %.9f %.9f %.9f %.12f %.12f %.12f %.12f\n", static_cast<double>(p.t_ns / 1000) * 1e-6,
                   p.p_w_i[0], p.p_w_i[1], p.p_w_i[2], p.q_w_i[0], p.q_w_i[1], p.q_w_i[2], p.q_w_i[3]);
    }
    std::fclose(tum);
    if (!classic_log.flush() || !fd_log.flush()) throw std::runtime_error("flush failed");
    std::printf("wrote %llu + %llu frames of 2000 epochs to %s\n",
                static_cast<unsigned long long>(classic_log.lines()), static_cast<unsigned long long>(fd_log.lines()),
                dir.string().c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "can_log_fixture: %s\n", e.what());
    return 1;
  }
}
