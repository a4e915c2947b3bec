// vio-eval against independently computed reference numbers on the field's own test trajectories.
//
// Data: ../shared/data (relative to the source root; VIO_SHARED_DATA_DIR): evo's test/data
// (MichaelGrupp/evo @ 26d0953) and rpg_trajectory_evaluation's results/ (uzh-rpg @ 8c8ceec5), with
// EuRoC ground truth from OpenVINS' ov_data for the rpg sequences without stamped_groundtruth.txt.
// Skipped with a message when the data folder is absent.
//
// Where the expected numbers come from: this file pins every statistic vio-eval reports (all
// alignments, RPE pair counts) against an independent numpy implementation; the agreement with the
// tools themselves (rpg_trajectory_evaluation and evo, run on these files) is
// eval_peer_agreement_test.cpp. Every number below was printed by
// tests/tools/eval_reference_numpy.py, an independent numpy implementation of the same definitions
// (TUM/rpg closest-unique association with 0.02 s tolerance, Umeyama 1991 se3/sim3, rpg's yaw-only
// closed form, rpg's ATE and 'initial_pose' relative error with truncate(pct * length, 2) distances and
// a 20 % distance tolerance), run with Debian's python3-numpy 1.24.2:
//   python3 tests/tools/eval_reference_numpy.py GT EST ALIGN      (from ../shared/data)
// The script prints 9 decimals; the tolerance below (1e-8 absolute + 1e-7 relative) covers that
// rounding and nothing more, so any change in association, alignment or metric definitions fails.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <iostream>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

#include "vio/tools/eval/eval_run.hpp"

namespace vio::tools {
namespace {

namespace fs = std::filesystem;

struct RpeRef {
  double distance_m;
  int pairs;
  double translation_pct_mean;
  double rotation_deg_per_m_mean;
};

struct Case {
  const char* name;
  const char* gt;
  const char* est;
  const char* align;
  int matched;
  double length_m;
  double scale;
  double ate_t[4];  // rmse, mean, median, max [m]
  double ate_r[2];  // rmse, max [deg]
  std::vector<RpeRef> rpe;
};

// Readable test listing instead of gtest's byte dump.
void PrintTo(const Case& c, std::ostream* os) { *os << c.name << " (" << c.align << ")"; }

const std::vector<Case>& cases() {
  static const std::vector<Case> k = {
    {"V102_se3", "evo_testdata/V102_groundtruth.csv", "evo_testdata/V102.txt", "se3", 794, 75.648904572, 1.000000000000,
     {0.091747331, 0.081535794, 0.077761407, 0.256152340}, {2.718184478, 9.912713883},
     {{7.56, 688, 1.500735124, 0.191592961},
      {15.12, 642, 0.886280730, 0.127180976},
      {22.69, 602, 0.556521324, 0.091630474},
      {30.25, 514, 0.483963153, 0.073429486},
      {37.82, 461, 0.336082062, 0.059492404}}},
    {"V102_posyaw", "evo_testdata/V102_groundtruth.csv", "evo_testdata/V102.txt", "posyaw", 794, 75.648904572, 1.000000000000,
     {0.091869237, 0.081770882, 0.077504570, 0.257866643}, {2.725555347, 9.984870487},
     {{7.56, 688, 1.500735124, 0.191592961},
      {15.12, 642, 0.886280730, 0.127180976},
      {22.69, 602, 0.556521324, 0.091630474},
      {30.25, 514, 0.483963153, 0.073429486},
      {37.82, 461, 0.336082062, 0.059492404}}},
    {"KITTI00_se3", "evo_testdata/KITTI_00_gt.txt", "evo_testdata/KITTI_00_ORB.txt", "se3", 4541, 3724.186990597, 1.000000000000,
     {1.303449715, 1.156997129, 1.065624770, 3.587949121}, {0.756300517, 6.752584454},
     {{372.41, 4235, 0.738539470, 0.002160244},
      {744.83, 3992, 0.470464110, 0.001076621},
      {1117.25, 3637, 0.269878904, 0.000617151},
      {1489.67, 3244, 0.227174227, 0.000571744},
      {1862.09, 2924, 0.185602425, 0.000413311}}},
    {"KITTI00_sim3", "evo_testdata/KITTI_00_gt.txt", "evo_testdata/KITTI_00_ORB.txt", "sim3", 4541, 3724.186990597, 1.004698076453,
     {0.937709074, 0.872692632, 0.844691013, 2.693499864}, {0.756300517, 6.752584454},
     {{372.41, 4235, 0.648587777, 0.002160244},
      {744.83, 3992, 0.426772860, 0.001076621},
      {1117.25, 3637, 0.248760617, 0.000617151},
      {1489.67, 3244, 0.214105396, 0.000571744},
      {1862.09, 2924, 0.169865777, 0.000413311}}},
    {"fr1xyz_se3", "evo_testdata/freiburg1_xyz-groundtruth.txt", "evo_testdata/freiburg1_xyz-rgbdslam.txt", "se3", 786, 8.016619672, 1.000000000000,
     {0.013473468, 0.012029476, 0.011175751, 0.034727202}, {2.051893732, 3.632682597},
     {{0.80, 671, 2.534780659, 1.073309399},
      {1.60, 604, 1.251301838, 0.567589147},
      {2.40, 539, 0.745943318, 0.356477314},
      {3.20, 472, 0.581251342, 0.277672468},
      {4.00, 410, 0.446516228, 0.211578048}}},
    {"rpg_vislam_rp_V1_02", "rpg_eval/results/euroc_vislam_mono/laptop/vislam_rp/laptop_vislam_rp_V1_02/stamped_groundtruth.txt", "rpg_eval/results/euroc_vislam_mono/laptop/vislam_rp/laptop_vislam_rp_V1_02/stamped_traj_estimate0.txt", "posyaw", 1355, 64.795577818, 1.000000000000,
     {0.065449801, 0.058134735, 0.055912566, 0.172608170}, {2.979991235, 7.598426621},
     {{6.47, 1166, 2.413412291, 0.433075810},
      {12.95, 1084, 1.214311488, 0.249056395},
      {19.43, 1012, 0.679618536, 0.133060539},
      {25.91, 888, 0.463639145, 0.079139616},
      {32.39, 774, 0.454397330, 0.073316874}}},
    {"rpg_vislam_rp_MH_04", "rpg_eval/results/euroc_vislam_mono/laptop/vislam_rp/laptop_vislam_rp_MH_04/stamped_groundtruth.txt", "rpg_eval/results/euroc_vislam_mono/laptop/vislam_rp/laptop_vislam_rp_MH_04/stamped_traj_estimate0.txt", "posyaw", 1347, 80.103846418, 1.000000000000,
     {0.168780007, 0.141634613, 0.110601086, 0.414287351}, {1.487968749, 3.200193125},
     {{8.01, 1132, 2.958327431, 0.145261765},
      {16.02, 1057, 1.873216865, 0.078748542},
      {24.03, 959, 1.501929855, 0.060497896},
      {32.04, 883, 1.238655868, 0.048514345},
      {40.05, 829, 0.813338808, 0.035895054}}},
    {"rpg_vislam_ba_V1_02", "rpg_eval/results/euroc_vislam_mono/laptop/vislam_ba/laptop_vislam_ba_V1_02/stamped_groundtruth.txt", "rpg_eval/results/euroc_vislam_mono/laptop/vislam_ba/laptop_vislam_ba_V1_02/stamped_ba_estimate0.txt", "posyaw", 264, 69.074402706, 1.000000000000,
     {0.021955730, 0.019550996, 0.017743754, 0.044318278}, {1.890104731, 2.372054586},
     {{6.90, 245, 1.362840628, 0.052577344},
      {13.81, 225, 0.656182886, 0.027095749},
      {20.72, 203, 0.383200354, 0.017661897},
      {27.62, 175, 0.286909417, 0.013799273},
      {34.53, 155, 0.178783436, 0.010794161}}},
    {"rpg_vio_mono_MH_01", "groundtruth/euroc/MH_01_easy.txt", "rpg_eval/results/euroc_mono_stereo/laptop/vio_mono/laptop_vio_mono_MH_01/stamped_traj_estimate.txt", "posyaw", 3638, 80.514470308, 1.000000000000,
     {0.210111715, 0.186808392, 0.196870857, 0.305490136}, {1.266886676, 2.365765742},
     {{8.05, 3318, 2.265358731, 0.079127052},
      {16.10, 2988, 1.666097742, 0.060039051},
      {24.15, 2703, 1.105920541, 0.046203494},
      {32.20, 2524, 0.908041951, 0.041804979},
      {40.25, 2233, 0.840842068, 0.037160009}}},
    {"rpg_vio_stereo_V2_01", "groundtruth/euroc/V2_01_easy.txt", "rpg_eval/results/euroc_mono_stereo/laptop/vio_stereo/laptop_vio_stereo_V2_01/stamped_traj_estimate.txt", "posyaw", 2240, 36.437148824, 1.000000000000,
     {0.063939984, 0.057044905, 0.049682254, 0.147264158}, {1.394909479, 3.021156248},
     {{3.64, 1994, 1.204456299, 0.214961042},
      {7.28, 1850, 0.781961304, 0.145774148},
      {10.93, 1669, 0.651121530, 0.104822002},
      {14.57, 1516, 0.626869109, 0.092863882},
      {18.21, 1349, 0.481799117, 0.085882766}}},
  };
  return k;
}

void expect_close(double got, double want, const std::string& what) {
  EXPECT_NEAR(got, want, 1e-8 + 1e-7 * std::abs(want)) << what;
}

class EvalDatasets : public ::testing::TestWithParam<Case> {};

TEST_P(EvalDatasets, MatchesIndependentReference) {
  const fs::path data = VIO_SHARED_DATA_DIR;
  const Case& c = GetParam();
  if (!fs::exists(data / c.gt) || !fs::exists(data / c.est)) {
    GTEST_SKIP() << "reference data not found: " << (data / c.gt) << " / " << (data / c.est)
                 << " (expected the read-only shared data next to the source tree, ../shared/data)";
  }
  const fs::path json = fs::temp_directory_path() / (std::string("vio_eval_ds_") + c.name + ".json");
  std::ostringstream out;
  std::ostringstream err;
  const int code = run_eval({"--gt", (data / c.gt).string(), "--est", (data / c.est).string(), "--align", c.align,
                             "--json", json.string()},
                            out, err);
  ASSERT_EQ(code, kExitOk) << err.str();
  std::cout << out.str();
  const YAML::Node j = YAML::LoadFile(json.string());
  fs::remove(json);

  EXPECT_EQ(j["alignment"].as<std::string>(), c.align);
  EXPECT_EQ(j["matched_poses"].as<int>(), c.matched);
  expect_close(j["length_m"].as<double>(), c.length_m, "length_m");
  expect_close(j["scale"].as<double>(), c.scale, "scale");
  const YAML::Node t = j["ate_translation_m"];
  expect_close(t["rmse"].as<double>(), c.ate_t[0], "ate_translation_m.rmse");
  expect_close(t["mean"].as<double>(), c.ate_t[1], "ate_translation_m.mean");
  expect_close(t["median"].as<double>(), c.ate_t[2], "ate_translation_m.median");
  expect_close(t["max"].as<double>(), c.ate_t[3], "ate_translation_m.max");
  expect_close(j["ate_rotation_deg"]["rmse"].as<double>(), c.ate_r[0], "ate_rotation_deg.rmse");
  expect_close(j["ate_rotation_deg"]["max"].as<double>(), c.ate_r[1], "ate_rotation_deg.max");
  ASSERT_EQ(j["rpe"].size(), c.rpe.size());
  for (std::size_t k = 0; k < c.rpe.size(); ++k) {
    const YAML::Node e = j["rpe"][k];
    const std::string at = " at rpe[" + std::to_string(k) + "]";
    expect_close(e["distance_m"].as<double>(), c.rpe[k].distance_m, "distance_m" + at);
    EXPECT_EQ(e["pairs"].as<int>(), c.rpe[k].pairs) << at;
    expect_close(e["translation_pct"].as<double>(), c.rpe[k].translation_pct_mean, "translation_pct" + at);
    expect_close(e["rotation_deg_per_m"].as<double>(), c.rpe[k].rotation_deg_per_m_mean, "rotation_deg_per_m" + at);
  }
}

INSTANTIATE_TEST_SUITE_P(FieldData, EvalDatasets, ::testing::ValuesIn(cases()),
                         [](const ::testing::TestParamInfo<Case>& param_info) { return std::string(param_info.param.name); });

}  // namespace
}  // namespace vio::tools
