#pragma once
// The sources of a replay (--replay DIR): the EuRoC dataset through ReplayImu/ReplayCamera paced by
// a ReplayClock at --speed, the calibration from the configuration or the dataset's sensor.yaml
// (replay_calibration.hpp), and the CAN output into --can-log when given.
#include "sensor_sources.hpp"

namespace vio::firmware {

// Exit codes: kExitInput when the dataset, its calibration or the --can-log file cannot be read or
// created.
SourcesResult make_replay_sources(const FirmwareConfig& config, const CliOptions& options);

}  // namespace vio::firmware
