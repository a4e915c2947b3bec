// vio-eval agrees with the field's own tools, run on their own files.
//
// The expected numbers were printed by the tools' own code, run outside this repository on the files
// in ../shared/data (see tools/eval/peer_reference/README.md for the exact procedure):
//   * rpg_trajectory_evaluation @ 8c8ceec5 (uzh-rpg): its Trajectory class (association, align_type
//     posyaw over all frames, compute_absolute_error, compute_relative_errors at the default 10..50 %
//     sub-trajectory lengths of the ground-truth length), with Debian's python3-numpy 1.24.2;
//   * evo @ 26d0953 (MichaelGrupp): evo.core.sync.associate_trajectories, PoseTrajectory3D.align
//     (Umeyama), metrics.APE for translation_part and rotation_angle_deg, with python3-scipy 1.10.1.
// Agreement is asserted to 1e-6 m / 1e-6 deg / 1e-6 % (the issue asks 1e-4 m); where the tools'
// association rules differ (evo keeps exact duplicate timestamps, we drop them) the bound is stated
// with the case. Skipped with a message when ../shared/data is absent.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "vio/tools/eval/eval_run.hpp"

namespace vio::tools {
namespace {

namespace fs = std::filesystem;

YAML::Node run_to_json(const std::vector<std::string>& args, const std::string& tag) {
  const fs::path json = fs::temp_directory_path() / ("vio_eval_peer_" + tag + ".json");
  std::vector<std::string> a = args;
  a.insert(a.end(), {"--json", json.string()});
  std::ostringstream out;
  std::ostringstream err;
  const int code = run_eval(a, out, err);
  EXPECT_EQ(code, kExitOk) << err.str();
  YAML::Node j = YAML::LoadFile(json.string());
  fs::remove(json);
  return j;
}

bool have(const fs::path& data, const char* a, const char* b) { return fs::exists(data / a) && fs::exists(data / b); }

struct RpgRpe {
  double distance_m;
  double translation_pct_mean;
  double rotation_deg_per_m_mean;
};
struct RpgCase {
  const char* name;
  const char* gt;
  const char* est;
  int matched;
  double ate_rmse_m;
  double ate_max_m;
  double ate_rot_rmse_deg;
  std::vector<RpgRpe> rpe;
};
void PrintTo(const RpgCase& c, std::ostream* os) { *os << c.name; }

const std::vector<RpgCase>& rpg_cases() {
  static const std::vector<RpgCase> k = {
    {"vislam_rp_MH_01", "groundtruth/euroc/MH_01_easy.txt", "rpg_eval/results/euroc_vislam_mono/laptop/vislam_rp/laptop_vislam_rp_MH_01/stamped_traj_estimate0.txt", 2660, 0.19635860123999815, 0.41050974176716987, 1.5737027846353975,
     {{8.06, 2.1122877635907003, 0.150941787362947}, {16.12, 1.3422912987856948, 0.09916515643546639}, {24.18, 1.08930630111278, 0.07636039087692402}, {32.25, 0.985274673614315, 0.06741564475188808}, {40.31, 0.9082634209503632, 0.06065895656598122}}},
    {"vislam_rp_MH_04", "groundtruth/euroc/MH_04_difficult.txt", "rpg_eval/results/euroc_vislam_mono/laptop/vislam_rp/laptop_vislam_rp_MH_04/stamped_traj_estimate0.txt", 1347, 0.1687800067090346, 0.41428735149638335, 1.4879687485727628,
     {{9.17, 2.8234722900938567, 0.13117451520289367}, {18.34, 1.6713424418329528, 0.06965807318213148}, {27.52, 1.4198585725267203, 0.052680138848437655}, {36.69, 1.0127743110548562, 0.040037063051779787}, {45.87, 0.6349634478017105, 0.030627558004656625}}},
    {"vislam_rp_V1_01", "groundtruth/euroc/V1_01_easy_original.txt", "rpg_eval/results/euroc_vislam_mono/laptop/vislam_rp/laptop_vislam_rp_V1_01/stamped_traj_estimate0.txt", 2039, 0.06320561734209718, 0.1393806445682063, 5.244999531153148,
     {{5.85, 5.17044981701282, 0.5792344008140641}, {11.71, 1.3395646592152204, 0.23934950823730972}, {17.57, 1.4517337879102474, 0.1797772778240354}, {23.43, 0.961685624444038, 0.10957713913905968}, {29.29, 0.6046334414851089, 0.11015770717221292}}},
    {"vislam_rp_V1_02", "groundtruth/euroc/V1_02_medium.txt", "rpg_eval/results/euroc_vislam_mono/laptop/vislam_rp/laptop_vislam_rp_V1_02/stamped_traj_estimate0.txt", 1355, 0.0654498009896647, 0.17260816995764755, 2.9799912353898637,
     {{7.58, 2.0064877612055976, 0.3982361551580611}, {15.17, 0.9662544404264175, 0.19675046967270776}, {22.76, 0.5561959400095221, 0.0980304119385683}, {30.35, 0.4967603058454553, 0.07838126256428438}, {37.94, 0.34670260948630827, 0.07686892712464889}}},
    {"vislam_rp_V2_03", "groundtruth/euroc/V2_03_difficult.txt", "rpg_eval/results/euroc_vislam_mono/laptop/vislam_rp/laptop_vislam_rp_V2_03/stamped_traj_estimate0.txt", 1625, 0.17976814127596805, 0.3851831660112518, 3.49517497723343,
     {{8.61, 2.4132450924436157, 0.48883702381811245}, {17.22, 1.4167197871871047, 0.2336683975271556}, {25.83, 0.9734076937959133, 0.16679674689492496}, {34.45, 0.9052431071994216, 0.1242101680622646}, {43.06, 0.7351200874774797, 0.09905363785089052}}},
    {"vio_mono_MH_01", "groundtruth/euroc/MH_01_easy.txt", "rpg_eval/results/euroc_mono_stereo/laptop/vio_mono/laptop_vio_mono_MH_01/stamped_traj_estimate.txt", 3638, 0.21011171499679465, 0.30549013614882287, 1.266886676293294,
     {{8.06, 2.2644445719221853, 0.07907918526121054}, {16.12, 1.6644512441209403, 0.060053638814974504}, {24.18, 1.104161040320857, 0.04624725183601336}, {32.25, 0.9063565859558942, 0.0414333476660443}, {40.31, 0.8431458571713857, 0.03712261220140476}}},
    {"vio_mono_V2_02", "groundtruth/euroc/V2_02_medium.txt", "rpg_eval/results/euroc_mono_stereo/laptop/vio_mono/laptop_vio_mono_V2_02/stamped_traj_estimate.txt", 2225, 0.10609983628094824, 0.25771828176331724, 2.850099119376554,
     {{8.32, 1.0416248496186518, 0.17765091476039552}, {16.64, 0.6938433491502726, 0.09417476012021465}, {24.96, 0.5524864228548664, 0.0695109543550433}, {33.29, 0.49142494704891343, 0.06452181410791014}, {41.61, 0.4214292929753005, 0.05748672482519487}}},
  };
  return k;
}

class RpgAgreement : public ::testing::TestWithParam<RpgCase> {};

TEST_P(RpgAgreement, PosyawAteAndRpeMatchRpgTrajectoryEvaluation) {
  const fs::path data = VIO_SHARED_DATA_DIR;
  const RpgCase& c = GetParam();
  if (!have(data, c.gt, c.est)) GTEST_SKIP() << "shared data absent: " << (data / c.est);
  // rpg's sub-trajectory lengths come from the whole ground-truth file's length; pass them as given.
  std::string dists;
  for (const auto& r : c.rpe) dists += (dists.empty() ? "" : ",") + std::to_string(r.distance_m);
  const YAML::Node j = run_to_json({"--gt", (data / c.gt).string(), "--est", (data / c.est).string(), "--align",
                                    "posyaw", "--rpe-distances", dists},
                                   c.name);
  EXPECT_EQ(j["matched_poses"].as<int>(), c.matched);
  EXPECT_NEAR(j["ate_translation_m"]["rmse"].as<double>(), c.ate_rmse_m, 1e-6);
  EXPECT_NEAR(j["ate_translation_m"]["max"].as<double>(), c.ate_max_m, 1e-6);
  EXPECT_NEAR(j["ate_rotation_deg"]["rmse"].as<double>(), c.ate_rot_rmse_deg, 1e-6);
  ASSERT_EQ(j["rpe"].size(), c.rpe.size());
  for (std::size_t k = 0; k < c.rpe.size(); ++k) {
    EXPECT_NEAR(j["rpe"][k]["distance_m"].as<double>(), c.rpe[k].distance_m, 1e-9);
    EXPECT_NEAR(j["rpe"][k]["translation_pct"].as<double>(), c.rpe[k].translation_pct_mean, 1e-6) << "rpe " << k;
    EXPECT_NEAR(j["rpe"][k]["rotation_deg_per_m"].as<double>(), c.rpe[k].rotation_deg_per_m_mean, 1e-6) << "rpe " << k;
  }
}

INSTANTIATE_TEST_SUITE_P(RpgResults, RpgAgreement, ::testing::ValuesIn(rpg_cases()),
                         [](const ::testing::TestParamInfo<RpgCase>& p) { return std::string(p.param.name); });

struct EvoApe {
  int matched;
  double t[4];  // translation rmse, mean, median, max [m]
  double rot_rmse_deg;
};

void expect_ape(const YAML::Node& j, const EvoApe& ref, double tol_m, double tol_deg) {
  EXPECT_EQ(j["matched_poses"].as<int>(), ref.matched);
  const char* keys[4] = {"rmse", "mean", "median", "max"};
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(j["ate_translation_m"][keys[k]].as<double>(), ref.t[k], tol_m) << keys[k];
  EXPECT_NEAR(j["ate_rotation_deg"]["rmse"].as<double>(), ref.rot_rmse_deg, tol_deg);
}

constexpr const char* kKittiGt = "evo_testdata/KITTI_00_gt.txt";
constexpr const char* kKittiEst = "evo_testdata/KITTI_00_ORB.txt";

TEST(EvoAgreement, KittiSe3AndSim3ByIndex) {
  const fs::path data = VIO_SHARED_DATA_DIR;
  if (!have(data, kKittiGt, kKittiEst)) GTEST_SKIP() << "shared data absent";
  const std::vector<std::string> base = {"--gt", (data / kKittiGt).string(), "--est", (data / kKittiEst).string()};
  auto with = [&](const char* align) {
    auto a = base;
    a.insert(a.end(), {"--align", align});
    return run_to_json(a, std::string("kitti_") + align);
  };
  expect_ape(with("se3"), EvoApe{4541, {1.3034497145650565, 1.1569971285390057, 1.065624769555858, 3.587949120678979}, 0.7563005141572693}, 1e-6, 1e-6);
  expect_ape(with("sim3"), EvoApe{4541, {0.9377090736114021, 0.8726926319693074, 0.8446910134862976, 2.6934998636134546}, 0.7563005141572693}, 1e-6, 1e-6);
  expect_ape(with("none"), EvoApe{4541, {7.790288882656827, 7.01175040166684, 6.801631674560281, 13.45850880738189}, 1.6095586706154705}, 1e-6, 1e-6);
}

TEST(EvoAgreement, TumRgbdFreiburg1WithEvosTolerance) {
  const fs::path data = VIO_SHARED_DATA_DIR;
  const char* gt = "evo_testdata/freiburg1_xyz-groundtruth.txt";
  const char* est = "evo_testdata/freiburg1_xyz-rgbdslam.txt";
  if (!have(data, gt, est)) GTEST_SKIP() << "shared data absent";
  // evo's default association: max_diff 0.01 s.
  const std::vector<std::string> base = {"--gt", (data / gt).string(), "--est", (data / est).string(), "--tolerance", "0.01"};
  auto a = base;
  a.insert(a.end(), {"--align", "se3"});
  expect_ape(run_to_json(a, "fr1_se3"), EvoApe{785, {0.013470088849733684, 0.012024498709110232, 0.011183186775061124, 0.03475954589500919}, 2.0576996020154494}, 1e-6, 1e-6);
  a = base;
  a.insert(a.end(), {"--align", "sim3"});
  expect_ape(run_to_json(a, "fr1_sim3"), EvoApe{785, {0.013389384904168198, 0.011986889624888907, 0.011133899090810763, 0.03484614485226124}, 2.0576996020154494}, 1e-6, 1e-6);
}

TEST(EvoAgreement, EurocV102DespiteDuplicateTimestamps) {
  const fs::path data = VIO_SHARED_DATA_DIR;
  const char* gt = "evo_testdata/V102_groundtruth.csv";
  const char* est = "evo_testdata/V102.txt";
  if (!have(data, gt, est)) GTEST_SKIP() << "shared data absent";
  const YAML::Node j = run_to_json({"--gt", (data / gt).string(), "--est", (data / est).string(), "--align", "se3",
                                    "--tolerance", "0.01"},
                                   "v102");
  // V102.txt repeats 4 timestamps; evo associates each copy (798 pairs), vio-eval keeps the first
  // pose of a repeated stamp (794). The statistics then differ by 2e-5 m (rmse) .. 3.4e-4 m (max).
  const EvoApe evo{798, {0.09172711520685754, 0.08152162194619848, 0.07791194901949505, 0.2558167338139715}, 2.7167713602780568};
  EXPECT_EQ(j["matched_poses"].as<int>(), evo.matched - 4);
  EXPECT_NEAR(j["ate_translation_m"]["rmse"].as<double>(), evo.t[0], 1e-4);
  EXPECT_NEAR(j["ate_translation_m"]["mean"].as<double>(), evo.t[1], 1e-4);
  EXPECT_NEAR(j["ate_translation_m"]["median"].as<double>(), evo.t[2], 5e-4);
  EXPECT_NEAR(j["ate_translation_m"]["max"].as<double>(), evo.t[3], 5e-4);
  EXPECT_NEAR(j["ate_rotation_deg"]["rmse"].as<double>(), evo.rot_rmse_deg, 5e-3);
}

}  // namespace
}  // namespace vio::tools
