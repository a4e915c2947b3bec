// vio-eval end to end (in-process): exit codes, messages, JSON keys, the PNG.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "vio/core/trajectory/trajectory_io.hpp"
#include "vio/tools/eval/eval_run.hpp"

namespace vio::tools {
namespace {

namespace fs = std::filesystem;

struct EvalRun {
  int code;
  std::string out;
  std::string err;
};

EvalRun run(const std::vector<std::string>& args) {
  std::ostringstream out;
  std::ostringstream err;
  const int code = run_eval(args, out, err);
  return {code, out.str(), err.str()};
}

class EvalCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("vio_eval_cli_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
                                        "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
    // A 20 s figure-eight at 20 Hz (gt) and a copy moved by a rigid transform plus a 5 cm x-offset on
    // every other pose (est), stamped 3 ms later.
    core::Trajectory gt;
    core::Trajectory est;
    const Eigen::Quaterniond q(Eigen::AngleAxisd(0.8, Eigen::Vector3d::UnitZ()));
    for (int k = 0; k < 400; ++k) {
      const double t = 0.05 * k;
      core::StampedPose p;
      p.t_ns = 1'000'000'000'000 + static_cast<int64_t>(k) * 50'000'000;
      p.position_m = Eigen::Vector3d(3.0 * std::sin(0.3 * t), 2.0 * std::sin(0.6 * t), 0.2 * std::cos(0.5 * t));
      p.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.3 * t, Eigen::Vector3d::UnitZ()));
      gt.poses.push_back(p);
      core::StampedPose e = p;
      e.t_ns += 3'000'000;
      e.position_m = q * (p.position_m + Eigen::Vector3d(k % 2 ? 0.05 : -0.05, 0, 0)) + Eigen::Vector3d(5, 1, 0);
      e.orientation = q * p.orientation;
      est.poses.push_back(e);
    }
    gt_ = (dir_ / "gt.csv").string();
    est_ = (dir_ / "est.txt").string();
    core::write_trajectory(gt_, gt, core::TrajectoryFormat::kEuroc);
    core::write_trajectory(est_, est, core::TrajectoryFormat::kTum);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path dir_;
  std::string gt_;
  std::string est_;
};

TEST_F(EvalCli, JsonHasTheKeysScriptsRelyOn) {
  const std::string json = (dir_ / "r.json").string();
  const EvalRun r = run({"--gt", gt_, "--est", est_, "--align", "se3", "--json", json});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  EXPECT_NE(r.out.find("ATE"), std::string::npos);
  const YAML::Node j = YAML::LoadFile(json);  // JSON is YAML
  EXPECT_EQ(j["alignment"].as<std::string>(), "se3");
  EXPECT_EQ(j["matched_poses"].as<int>(), 400);
  EXPECT_GT(j["length_m"].as<double>(), 10.0);
  for (const char* key : {"ate_translation_m", "ate_rotation_deg"}) {
    for (const char* stat : {"rmse", "mean", "median", "max"}) {
      EXPECT_TRUE(j[key][stat].IsDefined()) << key << "." << stat;
    }
  }
  // Every pose is 5 cm off after the exact rigid alignment (the ± offsets cancel in the mean).
  EXPECT_NEAR(j["ate_translation_m"]["rmse"].as<double>(), 0.05, 1e-3);
  EXPECT_NEAR(j["ate_translation_m"]["max"].as<double>(), 0.05, 2e-3);
  // The ±5 cm noise tilts the least-squares rotation only slightly (observed 6e-4 deg).
  EXPECT_LT(j["ate_rotation_deg"]["max"].as<double>(), 0.01);
  ASSERT_TRUE(j["rpe"].IsSequence());
  ASSERT_EQ(j["rpe"].size(), 5U);
  for (const YAML::Node& e : j["rpe"]) {
    EXPECT_GT(e["distance_m"].as<double>(), 0.0);
    EXPECT_TRUE(e["translation_pct"].IsDefined());
    EXPECT_TRUE(e["rotation_deg_per_m"].IsDefined());
  }
  EXPECT_EQ(j["transform_gt_est"]["R"].size(), 3U);
  EXPECT_DOUBLE_EQ(j["scale"].as<double>(), 1.0);
}

TEST_F(EvalCli, Sim3ReportsScale) {
  const std::string json = (dir_ / "r.json").string();
  const EvalRun r = run({"--gt", gt_, "--est", est_, "--align=sim3", "--json=" + json});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  EXPECT_NE(r.out.find("scale"), std::string::npos);
  EXPECT_NEAR(YAML::LoadFile(json)["scale"].as<double>(), 1.0, 1e-3);
}

TEST_F(EvalCli, RpeDistancesOption) {
  const std::string json = (dir_ / "r.json").string();
  ASSERT_EQ(run({"--gt", gt_, "--est", est_, "--rpe-distances", "1,2.5", "--json", json}).code, kExitOk);
  const YAML::Node j = YAML::LoadFile(json);
  ASSERT_EQ(j["rpe"].size(), 2U);
  EXPECT_DOUBLE_EQ(j["rpe"][1]["distance_m"].as<double>(), 2.5);
  EXPECT_EQ(j["alignment"].as<std::string>(), "posyaw");  // the default
}

TEST_F(EvalCli, PlotIsAReadablePng) {
  const std::string png = (dir_ / "plot.png").string();
  const EvalRun r = run({"--gt", gt_, "--est", est_, "--plot", png});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  const cv::Mat img = cv::imread(png, cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  EXPECT_GE(img.cols, 800);
  EXPECT_GE(img.rows, 800);
  // Not blank: the estimate's colour (BGR 30, 90, 230) appears.
  int est_pixels = 0;
  for (int v = 0; v < img.rows; ++v) {
    for (int u = 0; u < img.cols; ++u) {
      const cv::Vec3b p = img.at<cv::Vec3b>(v, u);
      est_pixels += (p[0] == 30 && p[1] == 90 && p[2] == 230) ? 1 : 0;
    }
  }
  EXPECT_GT(est_pixels, 200);
}

TEST_F(EvalCli, BadArgumentsExit2) {
  EXPECT_EQ(run({}).code, kExitBadArguments);
  EXPECT_EQ(run({"--gt", gt_}).code, kExitBadArguments);
  const EvalRun a = run({"--gt", gt_, "--est", est_, "--align", "affine"});
  EXPECT_EQ(a.code, kExitBadArguments);
  EXPECT_NE(a.err.find("--align: expected posyaw, se3, sim3 or none, got 'affine'"), std::string::npos) << a.err;
  EXPECT_EQ(run({"--gt", gt_, "--est", est_, "--tolerance", "-1"}).code, kExitBadArguments);
  EXPECT_EQ(run({"--gt", gt_, "--est", est_, "--rpe-distances", "1,x"}).code, kExitBadArguments);
  EXPECT_EQ(run({"--gt", gt_, "--est", est_, "--bogus"}).code, kExitBadArguments);
  EXPECT_EQ(run({"--gt", gt_, "--est", est_, "--offset"}).code, kExitBadArguments);
  EXPECT_EQ(run({"--gt", gt_, "--est", est_, "--offset", "1e300"}).code, kExitBadArguments);
  EXPECT_EQ(run({"--gt", gt_, "--est", est_, "--tolerance", "1e9"}).code, kExitBadArguments);
  EXPECT_EQ(run({"--help"}).code, kExitOk);
}

TEST_F(EvalCli, InvalidInputExit3NamesFileAndLine) {
  const std::string bad = (dir_ / "bad.txt").string();
  {
    std::ofstream f(bad);
    f << "# t x y z qx qy qz qw\n1.0 0 0 0 0 0 0 1\n2.0 0 0 0 0 0 0 1\n3.0 0 0\n";
  }
  const EvalRun r = run({"--gt", gt_, "--est", bad});
  EXPECT_EQ(r.code, kExitBadInput);
  EXPECT_NE(r.err.find(bad + ": line 4: expected 8 numbers (t x y z qx qy qz qw), got 3"), std::string::npos) << r.err;
  const EvalRun missing = run({"--gt", (dir_ / "nope.csv").string(), "--est", est_});
  EXPECT_EQ(missing.code, kExitBadInput);
  EXPECT_NE(missing.err.find("nope.csv: cannot open for reading"), std::string::npos) << missing.err;
}

TEST_F(EvalCli, NoOverlapExit4) {
  const EvalRun r = run({"--gt", gt_, "--est", est_, "--offset", "1000"});
  EXPECT_EQ(r.code, kExitTooFewMatches);
  EXPECT_NE(r.err.find("only 0 of 400 estimated poses"), std::string::npos) << r.err;
}

TEST_F(EvalCli, OffsetAndToleranceAffectMatching) {
  const std::string json = (dir_ / "r.json").string();
  // est is 3 ms late: with a 2 ms tolerance nothing matches unless the offset is given.
  EXPECT_EQ(run({"--gt", gt_, "--est", est_, "--tolerance", "0.002"}).code, kExitTooFewMatches);
  ASSERT_EQ(run({"--gt", gt_, "--est", est_, "--tolerance", "0.002", "--offset", "-0.003", "--json", json}).code, kExitOk);
  EXPECT_EQ(YAML::LoadFile(json)["matched_poses"].as<int>(), 400);
}

TEST_F(EvalCli, UnwritableOutputsAreReported) {
  const EvalRun r = run({"--gt", gt_, "--est", est_, "--json", (dir_ / "no_dir" / "r.json").string()});
  EXPECT_EQ(r.code, kExitOutputFailed);
  EXPECT_NE(r.err.find("r.json: cannot write"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace vio::tools
