// Trajectory formats: round trips, format detection and the error messages of bad input.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "vio/core/trajectory/trajectory_io.hpp"

namespace vio::core {
namespace {

Trajectory random_trajectory(std::size_t n, bool stamped, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-10.0, 10.0);
  Trajectory t;
  t.has_timestamps = stamped;
  int64_t t_ns = 1403715524907143168;
  for (std::size_t k = 0; k < n; ++k) {
    StampedPose p;
    t_ns += 4999999 + static_cast<int64_t>(k % 3);
    p.t_ns = stamped ? t_ns : static_cast<int64_t>(k);
    p.position_m = Eigen::Vector3d(u(rng), u(rng), u(rng));
    p.orientation = Eigen::Quaterniond(Eigen::Vector4d(u(rng), u(rng), u(rng), u(rng)).normalized());
    t.poses.push_back(p);
  }
  return t;
}

// q and -q are the same rotation; compare as rotations.
double rotation_difference(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return (a.toRotationMatrix() - b.toRotationMatrix()).cwiseAbs().maxCoeff();
}

// Round trips print 17 significant digits, so values come back bit-exact; the quaternion-to-matrix
// products in the comparison differ by a few ulp where the compiler fuses multiply-adds (aarch64).
constexpr double kFewUlp = 4e-15;

void expect_same(const Trajectory& a, const Trajectory& b, double tol, bool compare_stamps = true) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    if (compare_stamps) {
      EXPECT_EQ(a.poses[k].t_ns, b.poses[k].t_ns) << "pose " << k;
    }
    EXPECT_LT((a.poses[k].position_m - b.poses[k].position_m).cwiseAbs().maxCoeff(), tol) << "pose " << k;
    EXPECT_LT(rotation_difference(a.poses[k].orientation, b.poses[k].orientation), tol) << "pose " << k;
  }
}

Trajectory round_trip(const Trajectory& t, TrajectoryFormat f, const std::string& name) {
  std::ostringstream s;
  write_trajectory(s, t, f);
  EXPECT_EQ(detect_trajectory_format(s.str(), name), f) << s.str().substr(0, 200);
  return parse_trajectory(s.str(), name);  // detected, not forced
}

TEST(TrajectoryIo, TumRoundTripKeepsNanosecondsAndFullPrecision) {
  const Trajectory t = random_trajectory(50, true, 1);
  const Trajectory r = round_trip(t, TrajectoryFormat::kTum, "est.txt");
  EXPECT_TRUE(r.has_timestamps);
  expect_same(t, r, kFewUlp);
}

TEST(TrajectoryIo, EurocRoundTripWritesWFirst) {
  const Trajectory t = random_trajectory(50, true, 2);
  std::ostringstream s;
  write_trajectory(s, t, TrajectoryFormat::kEuroc);
  // Second line, 5th field is q_w.
  std::istringstream in(s.str());
  std::string header, first;
  std::getline(in, header);
  std::getline(in, first);
  EXPECT_NE(header.find("q_RS_w"), std::string::npos);
  char buf[64];
  std::snprintf(buf, sizeof buf, ",%.17g,", t.poses[0].orientation.w());
  EXPECT_NE(first.find(buf), std::string::npos) << first;
  expect_same(t, round_trip(t, TrajectoryFormat::kEuroc, "data.csv"), kFewUlp);
}

TEST(TrajectoryIo, KittiRoundTripUsesIndexAsStamp) {
  const Trajectory t = random_trajectory(30, false, 3);
  const Trajectory r = round_trip(t, TrajectoryFormat::kKitti, "00.txt");
  EXPECT_FALSE(r.has_timestamps);
  for (std::size_t k = 0; k < r.size(); ++k) {
    EXPECT_EQ(r.poses[k].t_ns, static_cast<int64_t>(k));
  }
  expect_same(t, r, 1e-14);
}

TEST(TrajectoryIo, TumAcceptsCommasCommentsCrlfAndScientificStamps) {
  const std::string text =
      "# timestamp tx ty tz qx qy qz qw\r\n"
      "\r\n"
      "1.403715529112143517e+09, 1, 2, 3, 0, 0, 0, 1\r\n"
      "  # an indented comment\n"
      "1403715529.212142944 4 5 6 0 0 0.70710678 0.70710678\n";
  const Trajectory t = parse_trajectory(text, "x.txt");
  ASSERT_EQ(t.size(), 2U);
  EXPECT_EQ(t.poses[0].t_ns, 1403715529112143517);
  EXPECT_EQ(t.poses[1].t_ns, 1403715529212142944);
  EXPECT_EQ(t.poses[1].position_m, Eigen::Vector3d(4, 5, 6));
  EXPECT_NEAR(t.poses[1].orientation.norm(), 1.0, 1e-15);
  EXPECT_NEAR(t.poses[1].orientation.z(), std::sqrt(0.5), 1e-8);
}

TEST(TrajectoryIo, EurocStateFileIgnoresVelocityAndBiasColumns) {
  const std::string text =
      "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z [], v_RS_R_x [m s^-1], "
      "v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad s^-1], b_w_RS_S_z [rad s^-1], "
      "b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], b_a_RS_S_z [m s^-2]\n"
      "1403715524907143168,0.515356,1.996773,0.971104,0.161996,0.789985,-0.205376,0.554528,-0.002276,-0.009616,"
      "-0.005214,-0.002153,0.020744,0.075806,-0.013337,0.103464,0.093086\n";
  EXPECT_EQ(detect_trajectory_format(text, "V102_groundtruth.csv"), TrajectoryFormat::kEuroc);
  const Trajectory t = parse_trajectory(text, "V102_groundtruth.csv");
  ASSERT_EQ(t.size(), 1U);
  EXPECT_EQ(t.poses[0].t_ns, 1403715524907143168);
  const Eigen::Quaterniond q = t.poses[0].orientation;
  const double n = std::sqrt(0.161996 * 0.161996 + 0.789985 * 0.789985 + 0.205376 * 0.205376 + 0.554528 * 0.554528);
  EXPECT_NEAR(q.w(), 0.161996 / n, 1e-15);
  EXPECT_NEAR(q.x(), 0.789985 / n, 1e-15);
}

TEST(TrajectoryIo, DetectsEurocFromNanosecondStampsWithoutHeader) {
  EXPECT_EQ(detect_trajectory_format("1403715524907143168,0,0,0,1,0,0,0\n", "poses"), TrajectoryFormat::kEuroc);
  EXPECT_EQ(detect_trajectory_format("1 0 0 0 0 1 0 0 0 0 1 0\n", "poses.txt"), TrajectoryFormat::kKitti);
  EXPECT_EQ(detect_trajectory_format("0.1 0 0 0 0 0 0 1\n", "poses.csv"), TrajectoryFormat::kTum);
}

// Every message must name the file and the line, and say what was expected.
void expect_error(const std::string& text, std::size_t line, const std::string& fragment,
                  std::optional<TrajectoryFormat> format = std::nullopt) {
  try {
    (void)parse_trajectory(text, "traj_under_test.txt", format);
    ADD_FAILURE() << "no error for:\n" << text;
  } catch (const TrajectoryError& e) {
    const std::string what = e.what();
    EXPECT_EQ(e.file(), "traj_under_test.txt");
    EXPECT_EQ(e.line(), line) << what;
    EXPECT_EQ(what.rfind("traj_under_test.txt: ", 0), 0U) << what;
    if (line > 0) {
      EXPECT_NE(what.find("line " + std::to_string(line) + ": "), std::string::npos) << what;
    }
    EXPECT_NE(what.find(fragment), std::string::npos) << "message: " << what << "\nexpected to contain: " << fragment;
  }
}

TEST(TrajectoryIoErrors, TooFewNumbersNamesLineAndCount) {
  expect_error("# header\n0.0 0 0 0 0 0 0 1\n0.1 0 0 0 0\n", 3, "expected 8 numbers (t x y z qx qy qz qw), got 5");
}

TEST(TrajectoryIoErrors, NotANumberNamesField) {
  expect_error("0.0 0 0 0 0 0 0 1\n0.1 0 zero 0 0 0 0 1\n", 2, "field 'y': expected a finite number, got 'zero'");
  expect_error("0.0 0 0 0 0 0 0 1\n0.1 0 0 nan 0 0 0 1\n", 2, "field 'z': expected a finite number, got 'nan'");
  expect_error("abc 0 0 0 0 0 0 1\n", 1, "field 't': expected a timestamp in seconds, got 'abc'", TrajectoryFormat::kTum);
}

TEST(TrajectoryIoErrors, QuaternionFarFromUnitNorm) {
  expect_error("0.0 0 0 0 0 0 0 1\n0.1 0 0 0 0 0 0 0.5\n", 2, "has norm 0.5, expected 1");
  expect_error("0.0 0 0 0 0 0 0 0\n", 1, "has norm 0, expected 1");
}

TEST(TrajectoryIoErrors, DecreasingTimestampIsReportedWithBothLines) {
  expect_error("1.0 0 0 0 0 0 0 1\n\n0.5 0 0 0 0 0 0 1\n", 3,
               "timestamp 0.500000000 s is earlier than 1.000000000 s on line 1; expected non-decreasing timestamps");
}

TEST(TrajectoryIoErrors, DuplicateTimestampKeepsFirstAndWarns) {
  const Trajectory t = parse_trajectory("1.0 1 0 0 0 0 0 1\n1.0 2 0 0 0 0 0 1\n2.0 3 0 0 0 0 0 1\n", "dup.txt");
  ASSERT_EQ(t.size(), 2U);
  EXPECT_EQ(t.poses[0].position_m.x(), 1.0);
  ASSERT_EQ(t.warnings.size(), 1U);
  EXPECT_NE(t.warnings[0].find("dup.txt: line 2: duplicate timestamp 1.000000000 s (same as line 1)"), std::string::npos)
      << t.warnings[0];
}

TEST(TrajectoryIoErrors, InconsistentColumnCount) {
  expect_error("1403715524907143168,0,0,0,1,0,0,0,9\n1403715524912143104,0,0,0,1,0,0,0\n", 2,
               "expected 9 numbers like the first data line (line 1), got 8");
}

TEST(TrajectoryIoErrors, EmptyField) {
  expect_error("0.0,0,,0,0,0,0,1\n", 1, "field 3 is empty", TrajectoryFormat::kTum);
}

TEST(TrajectoryIoErrors, TimestampsOutsideTheRepresentableRange) {
  expect_error("1e300 0 0 0 0 0 0 1\n", 1, "field 't': expected a timestamp in seconds, got '1e300'", TrajectoryFormat::kTum);
  expect_error("9000000000000000000,0,0,0,1,0,0,0\n", 1, "expected an integer timestamp in nanoseconds",
               TrajectoryFormat::kEuroc);
}

TEST(TrajectoryIoErrors, EurocNeedsIntegerNanoseconds) {
  expect_error("1403715524907143168,0,0,0,1,0,0,0\n1.4e18,0,0,0,1,0,0,0\n", 2,
               "expected an integer timestamp in nanoseconds, got '1.4e18'", TrajectoryFormat::kEuroc);
}

TEST(TrajectoryIoErrors, KittiRowsMustHoldARotation) {
  expect_error("1 0 0 0 0 1 0 0 0 0 1 0\n2 0 0 0 0 1 0 0 0 0 1 0\n", 2, "expected a rotation matrix");
  // A reflection (det -1) is not a rotation either.
  expect_error("1 0 0 0 0 1 0 0 0 0 -1 0\n", 1, "det = -1", TrajectoryFormat::kKitti);
  expect_error("1 0 0 0 0 1 0 0 0 0 1\n", 1, "expected 12 numbers (3x4 row-major pose", TrajectoryFormat::kKitti);
}

TEST(TrajectoryIoErrors, EmptyOrUndetectableFile) {
  expect_error("# only a comment\n\n", 0, "no data lines");
  expect_error("1 2 3\n", 1, "cannot detect the format: expected 8 numbers (TUM");
}

TEST(TrajectoryIoErrors, MissingFileNamesThePath) {
  const std::filesystem::path p = std::filesystem::temp_directory_path() / "vio_no_such_trajectory_file.txt";
  try {
    (void)read_trajectory(p);
    ADD_FAILURE() << "no error";
  } catch (const TrajectoryError& e) {
    EXPECT_NE(std::string(e.what()).find(p.string() + ": cannot open for reading"), std::string::npos) << e.what();
  }
}

TEST(TrajectoryIo, ReadAndWriteFiles) {
  const std::filesystem::path p = std::filesystem::temp_directory_path() / "vio_trajectory_io_test.csv";
  const Trajectory t = random_trajectory(10, true, 4);
  write_trajectory(p, t, TrajectoryFormat::kEuroc);
  TrajectoryFormat used = TrajectoryFormat::kTum;
  const Trajectory r = read_trajectory(p, std::nullopt, &used);
  EXPECT_EQ(used, TrajectoryFormat::kEuroc);
  expect_same(t, r, kFewUlp);
  std::filesystem::remove(p);
}

TEST(TrajectoryIoErrors, GarbageNeverCrashes) {
  // Random bytes, random separators: every input either parses or throws TrajectoryError.
  std::mt19937 rng(7);
  const std::string alphabet = "0123456789.,-+e# \t\nabcNn\r";
  std::uniform_int_distribution<std::size_t> pick(0, alphabet.size() - 1);
  std::uniform_int_distribution<std::size_t> len(0, 300);
  for (int k = 0; k < 2000; ++k) {
    std::string s;
    const std::size_t n = len(rng);
    for (std::size_t i = 0; i < n; ++i) {
      s += alphabet[pick(rng)];
    }
    try {
      (void)parse_trajectory(s, "fuzz.txt");
    } catch (const TrajectoryError&) {
    }
  }
}

}  // namespace
}  // namespace vio::core
