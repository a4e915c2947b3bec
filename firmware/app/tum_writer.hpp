#pragma once
// TumWriter: the published poses as TUM lines (t x y z qx qy qz qw, t in seconds: the IMU/body
// frame's position and orientation in the world frame) for --trajectory-out. Runs on the non-RT
// health thread, draining the publisher's pose ring.
#include <cstdint>
#include <cstdio>
#include <string>

#include "vio/firmware/pose_publisher.hpp"

namespace vio::firmware {

class TumWriter {
 public:
  explicit TumWriter(const std::string& path) : file_(path.empty() ? nullptr : std::fopen(path.c_str(), "w")) {}
  ~TumWriter() {
    if (file_ != nullptr) std::fclose(file_);
  }
  TumWriter(const TumWriter&) = delete;
  TumWriter& operator=(const TumWriter&) = delete;
  bool ok() const { return file_ != nullptr; }
  std::uint64_t drain(PosePublisher& publisher) {
    std::uint64_t n = 0;
    PublishedPose p;
    while (publisher.pop_pose(p)) {
      if (file_ != nullptr) {
        std::fprintf(file_, "%lld.%09lld %.6f %.6f %.6f %.9f %.9f %.9f %.9f\n",
                     static_cast<long long>(p.t_ns / 1'000'000'000), static_cast<long long>(p.t_ns % 1'000'000'000),
                     p.p_w_m[0], p.p_w_m[1], p.p_w_m[2], p.q_w_i[0], p.q_w_i[1], p.q_w_i[2], p.q_w_i[3]);
      }
      ++n;
    }
    if (file_ != nullptr) std::fflush(file_);
    return n;
  }

 private:
  std::FILE* file_;
};

}  // namespace vio::firmware
