#pragma once
// Private: the Kalibr readers on an already parsed YAML node, so that a camchain or imu.yaml can also
// sit inline in the board configuration (firmware_config.cpp). prefix is the key path of that node
// ("" for a file of its own), so messages name e.g. 'calibration.camchain.cam0.intrinsics'.
#include <string>

#include <yaml-cpp/yaml.h>

#include "vio/firmware/kalibr_camchain.hpp"
#include "vio/firmware/kalibr_imu.hpp"
#include "yaml_reader.hpp"

namespace vio::firmware::detail {

KalibrCamchain read_kalibr_camchain(const YamlReader& rd, const YAML::Node& root, const std::string& prefix);
KalibrImu read_kalibr_imu(const YamlReader& rd, const YAML::Node& root, const std::string& prefix);

}  // namespace vio::firmware::detail
