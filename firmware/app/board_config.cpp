#include "board_config.hpp"

#include <pthread.h>
#include <sched.h>

#include <cstring>

namespace vio::firmware {

SensorPipelineConfig pipeline_config(const FirmwareConfig& config, bool fifo) {
  SensorPipelineConfig p;
  auto apply = [fifo](rt::RtThreadConfig& t, const ThreadPlacement& placement) {
    t.cpu = placement.cpu;
    t.fifo_priority = fifo ? placement.priority : 0;
  };
  apply(p.imu_thread, config.threads.imu);
  apply(p.camera_thread, config.threads.camera);
  apply(p.estimator_thread, config.threads.estimator);
  apply(p.publisher_thread, config.threads.publisher);
  apply(p.frontend_thread, config.threads.frontend);  // used when the estimator has a front-end stage
  return p;
}

PoseCanConfig pose_can_config(const FirmwareConfig& config) {
  PoseCanConfig c;
  const double imu_hz = config.sensors.imu.rate_hz;
  const std::uint16_t pose = epoch_divider(imu_hz, config.can.pose_rate_hz);
  const std::uint16_t twist = epoch_divider(imu_hz, config.can.twist_rate_hz);
  c.base_id = config.can.base_id;
  if (config.can.classic) {
    c.classic_divider = {pose, pose, pose, pose, pose, twist, twist};
  } else {
    c.classic_divider = {0, 0, 0, 0, 0, 0, 0};
  }
  c.fd_divider = config.can.fd ? pose : std::uint16_t{0};
  return c;
}

InboundCanReceiverConfig inbound_can_config(const FirmwareConfig& config, bool fifo) {
  InboundCanReceiverConfig c;
  c.base_id = config.can.base_id;
  c.commands = config.can.commands;
  c.wheel_speed = config.can.wheel_speed;
  c.thread.name = "vio-can-rx";
  c.thread.cpu = config.threads.can_rx.cpu;
  c.thread.fifo_priority = fifo ? config.threads.can_rx.priority : 0;
  return c;
}

std::string place_current_thread(const ThreadPlacement& placement) {
  std::string refused;
  if (placement.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(static_cast<std::size_t>(placement.cpu), &set);
    if (const int rc = pthread_setaffinity_np(pthread_self(), sizeof set, &set); rc != 0) {
      refused += "cpu " + std::to_string(placement.cpu) + ": " + std::strerror(rc);
    }
  }
  if (placement.priority > 0) {
    sched_param sp{};
    sp.sched_priority = placement.priority;
    if (const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp); rc != 0) {
      refused += std::string(refused.empty() ? "" : "; ") + "SCHED_FIFO " + std::to_string(placement.priority) + ": " +
                 std::strerror(rc);
    }
  }
  return refused;
}

}  // namespace vio::firmware
