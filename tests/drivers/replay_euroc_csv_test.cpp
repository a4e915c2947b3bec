// EuRoC data.csv parsers: tolerance (CRLF, spaces, comments) and error messages naming file/line.
#include <gtest/gtest.h>

#include <initializer_list>
#include <string>
#include <vector>

#include "vio/drivers/replay/euroc_csv.hpp"
#include "vio/drivers/replay/euroc_format_error.hpp"

namespace vio::drivers {
namespace {

std::string error_of(const auto& fn) {
  try {
    fn();
  } catch (const EurocFormatError& e) {
    return e.what();
  }
  return "<no error>";
}

TEST(ReplayEurocCsv, ImuParsesCrlfSpacesAndComments) {
  const std::string text =
      "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],a_RS_S_x [m s^-2],a_RS_S_y "
      "[m s^-2],a_RS_S_z [m s^-2]\r\n"
      "1403715273262142976,-0.0020943951023931952,0.017453292519943295,0.07749261878854824,"
      "9.0874956666666655,0.13075533333333333,-3.6938381666666662\r\n"
      "\r\n"
      "# a comment in the middle\n"
      "  1403715273267142912 , -1e-3 ,+2.5, 0 , 1,2 ,3  \n";
  EurocCsvReport report;
  const auto rows = parse_euroc_imu_csv(text, "imu0/data.csv", {}, report);
  ASSERT_EQ(rows.size(), 2U);
  EXPECT_EQ(rows[0].t_ns, 1403715273262142976);
  EXPECT_EQ(rows[0].gyro_rps[0], -0.0020943951023931952);
  EXPECT_EQ(rows[0].accel_mps2[2], -3.6938381666666662);
  EXPECT_EQ(rows[1].t_ns, 1403715273267142912);
  EXPECT_EQ(rows[1].gyro_rps[0], -1e-3);
  EXPECT_EQ(rows[1].gyro_rps[1], 2.5);
  EXPECT_EQ(rows[1].accel_mps2[2], 3.0);
  EXPECT_EQ(report.rows_accepted, 2U);
}

TEST(ReplayEurocCsv, ImuWrongFieldCountNamesFileAndLine) {
  const std::string msg = error_of([] {
    EurocCsvReport r;
    parse_euroc_imu_csv("#h\n1,0,0,0,0,0,0\n2,0,0,0,0\n", "mav0/imu0/data.csv", {}, r);
  });
  EXPECT_NE(msg.find("mav0/imu0/data.csv:3:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("found 5"), std::string::npos) << msg;
  EXPECT_NE(msg.find("expected 7"), std::string::npos) << msg;
}

TEST(ReplayEurocCsv, ImuBadNumberNamesField) {
  const std::string msg = error_of([] {
    EurocCsvReport r;
    parse_euroc_imu_csv("1,0,0,abc,0,0,0\n", "imu.csv", {}, r);
  });
  EXPECT_NE(msg.find("imu.csv:1:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("w_RS_S_z"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'abc'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("expected a finite decimal number"), std::string::npos) << msg;
}

TEST(ReplayEurocCsv, NonFiniteValuesAreRejected) {
  for (const char* bad : {"nan", "inf", "-inf", "1e999", ""}) {
    const std::string text = std::string("1,0,0,0,0,0,") + bad + "\n";
    const std::string msg = error_of([&] {
      EurocCsvReport r;
      parse_euroc_imu_csv(text, "imu.csv", {}, r);
    });
    EXPECT_NE(msg.find("expected a finite decimal number"), std::string::npos) << bad << ": " << msg;
  }
}

TEST(ReplayEurocCsv, BadTimestampIsAnError) {
  for (const char* bad : {"-5", "12.5", "abc", "99999999999999999999"}) {
    const std::string text = std::string(bad) + ",x.png\n";
    const std::string msg = error_of([&] {
      EurocCsvReport r;
      parse_euroc_image_csv(text, "cam0/data.csv", {}, r);
    });
    EXPECT_NE(msg.find("cam0/data.csv:1: timestamp"), std::string::npos) << bad << ": " << msg;
    EXPECT_NE(msg.find("non-negative integer number of nanoseconds"), std::string::npos) << msg;
  }
}

TEST(ReplayEurocCsv, DuplicateTimestampIsAnError) {
  const std::string msg = error_of([] {
    EurocCsvReport r;
    parse_euroc_image_csv("#timestamp [ns],filename\n10,a.png\n10,b.png\n", "cam0/data.csv", {}, r);
  });
  EXPECT_NE(msg.find("cam0/data.csv:3: duplicate timestamp 10 (also on line 2)"), std::string::npos) << msg;
}

TEST(ReplayEurocCsv, NonMonotonicTimestampIsAnError) {
  const std::string msg = error_of([] {
    EurocCsvReport r;
    parse_euroc_imu_csv("20,0,0,0,0,0,0\n10,0,0,0,0,0,0\n", "imu0/data.csv", {}, r);
  });
  EXPECT_NE(msg.find("imu0/data.csv:2: timestamp 10 is earlier than 20 on line 1"), std::string::npos) << msg;
  EXPECT_NE(msg.find("strictly increasing"), std::string::npos) << msg;
}

TEST(ReplayEurocCsv, OutOfOrderRowsCanBeSkippedAndCounted) {
  EurocCsvOptions opt;
  opt.on_bad_timestamp = EurocBadTimestamp::skip;
  EurocCsvReport r;
  const auto rows = parse_euroc_image_csv("10,a.png\n10,b.png\n5,c.png\n20,d.png\n15,e.png\n30,f.png\n",
                                          "cam0/data.csv", opt, r);
  ASSERT_EQ(rows.size(), 3U);
  EXPECT_EQ(rows[0].filename, "a.png");
  EXPECT_EQ(rows[1].filename, "d.png");
  EXPECT_EQ(rows[2].filename, "f.png");
  EXPECT_EQ(r.skipped_duplicate, 1U);
  EXPECT_EQ(r.skipped_non_monotonic, 2U);
  EXPECT_EQ(r.rows_accepted, 3U);
  ASSERT_EQ(r.warnings.size(), 3U);
  EXPECT_NE(r.warnings[0].find("cam0/data.csv:2:"), std::string::npos) << r.warnings[0];
}

// IMU rows with the given stamps (all values zero), one per line after a header.
std::string imu_text(std::initializer_list<int64_t> stamps) {
  std::string text = "#timestamp [ns],w_x,w_y,w_z,a_x,a_y,a_z\n";
  for (const int64_t t : stamps) text += std::to_string(t) + ",0,0,0,0,0,9.81\n";
  return text;
}

std::vector<int64_t> stamps_of(const std::vector<EurocImuRow>& rows) {
  std::vector<int64_t> out;
  for (const auto& r : rows) out.push_back(r.t_ns);
  return out;
}

EurocCsvOptions skip_bad() {
  EurocCsvOptions opt;
  opt.on_bad_timestamp = EurocBadTimestamp::skip;
  return opt;
}

TEST(ReplayEurocCsv, ForwardOutlierIsRejectedNamingItsOwnLine) {
  const std::string text = imu_text({10, 20, 1000, 30, 40, 50});
  const std::string msg = error_of([&] {
    EurocCsvReport r;
    parse_euroc_imu_csv(text, "imu0/data.csv", {}, r);
  });
  // The outlier is line 4 (header, 10, 20, 1000), not the in-order rows after it.
  EXPECT_NE(msg.find("imu0/data.csv:4: timestamp 1000 jumps ahead of the rows after it (30 on line 5, 40 on line 6), "
                     "980 ns after 20 on line 3; expected strictly increasing timestamps"),
            std::string::npos)
      << msg;
}

TEST(ReplayEurocCsv, ForwardOutlierIsSkippedAloneAndCounted) {
  EurocCsvReport r;
  const auto rows = parse_euroc_imu_csv(imu_text({10, 20, 1000, 30, 40, 50}), "imu0/data.csv", skip_bad(), r);
  EXPECT_EQ(stamps_of(rows), (std::vector<int64_t>{10, 20, 30, 40, 50})) << "only the outlier goes";
  EXPECT_EQ(r.skipped_forward_jump, 1U);
  EXPECT_EQ(r.skipped_non_monotonic, 0U);
  EXPECT_EQ(r.skipped(), 1U);
  EXPECT_EQ(r.skipped_before_row, (std::vector<std::size_t>{2}));
  ASSERT_EQ(r.warnings.size(), 1U);
  EXPECT_NE(r.warnings[0].find("imu0/data.csv:4:"), std::string::npos) << r.warnings[0];
  EXPECT_NE(r.warnings[0].find("(row skipped)"), std::string::npos) << r.warnings[0];

  // On the first row there is no row before it to compare with; the two after it decide.
  EurocCsvReport r2;
  const auto rows2 = parse_euroc_imu_csv(imu_text({5000, 10, 20, 30}), "imu0/data.csv", skip_bad(), r2);
  EXPECT_EQ(stamps_of(rows2), (std::vector<int64_t>{10, 20, 30}));
  EXPECT_EQ(r2.skipped_forward_jump, 1U);
  EXPECT_EQ(r2.skipped_before_row, (std::vector<std::size_t>{0}));
}

TEST(ReplayEurocCsv, SwappedNeighboursAreOutOfOrderNotAJump) {
  const std::string text = imu_text({10, 30, 20, 40, 50});
  const std::string msg = error_of([&] {
    EurocCsvReport r;
    parse_euroc_imu_csv(text, "imu0/data.csv", {}, r);
  });
  EXPECT_NE(msg.find("imu0/data.csv:4: timestamp 20 is earlier than 30 on line 3"), std::string::npos) << msg;
  EurocCsvReport r;
  const auto rows = parse_euroc_imu_csv(text, "imu0/data.csv", skip_bad(), r);
  EXPECT_EQ(stamps_of(rows), (std::vector<int64_t>{10, 30, 40, 50}));
  EXPECT_EQ(r.skipped_non_monotonic, 1U);
  EXPECT_EQ(r.skipped_forward_jump, 0U);
  EXPECT_EQ(r.skipped_before_row, (std::vector<std::size_t>{2}));
}

TEST(ReplayEurocCsv, AllThreeFaultsInOneFileAreCountedApart) {
  // dup of 20, a swap of 50/40, an outlier 9000, and a forward gap (70 -> 200) that is legitimate.
  EurocCsvReport r;
  const auto rows = parse_euroc_imu_csv(imu_text({10, 20, 20, 30, 50, 40, 60, 9000, 70, 200, 210}), "imu0/data.csv",
                                        skip_bad(), r);
  EXPECT_EQ(stamps_of(rows), (std::vector<int64_t>{10, 20, 30, 50, 60, 70, 200, 210}));
  EXPECT_EQ(r.skipped_duplicate, 1U);
  EXPECT_EQ(r.skipped_non_monotonic, 1U);
  EXPECT_EQ(r.skipped_forward_jump, 1U);
  EXPECT_EQ(r.rows_accepted, rows.size());
  EXPECT_EQ(r.skipped_before_row, (std::vector<std::size_t>{2, 4, 5}));
}

TEST(ReplayEurocCsv, ImageFileNameMustStayInDataFolder) {
  for (const char* bad : {"../x.png", "/etc/passwd", "sub/x.png", ""}) {
    const std::string text = std::string("1,") + bad + "\n";
    const std::string msg = error_of([&] {
      EurocCsvReport r;
      parse_euroc_image_csv(text, "cam0/data.csv", {}, r);
    });
    EXPECT_NE(msg.find("cam0/data.csv:1: filename"), std::string::npos) << bad << ": " << msg;
  }
}

TEST(ReplayEurocCsv, GroundTruthQuaternionOrderIsConverted) {
  EurocCsvReport r;
  const auto rows = parse_euroc_groundtruth_csv(
      "#timestamp, p_RS_R_x [m], ...\n"
      "1403715273262142976,0.878895,2.1834,0.948427,0.069433,-0.824237,-0.106942,-0.551702,0.00157587,0.00179383,"
      "-0.00231615,-0.00224703,0.0215352,0.0770299,-0.0180115,0.0659796,0.0309774\n",
      "gt.csv", {}, r);
  ASSERT_EQ(rows.size(), 1U);
  EXPECT_EQ(rows[0].p_w_i_m[1], 2.1834);
  EXPECT_EQ(rows[0].q_w_i_xyzw[3], 0.069433);   // w
  EXPECT_EQ(rows[0].q_w_i_xyzw[0], -0.824237);  // x
  EXPECT_EQ(rows[0].accel_bias_mps2[2], 0.0309774);
  // And back: the formatted row parses to the identical values.
  const std::string line = format_euroc_groundtruth_row(rows[0]);
  EurocCsvReport r2;
  const auto again = parse_euroc_groundtruth_csv(line, "gt2.csv", {}, r2);
  ASSERT_EQ(again.size(), 1U);
  EXPECT_EQ(again[0].q_w_i_xyzw, rows[0].q_w_i_xyzw);
  EXPECT_EQ(again[0].v_w_i_mps, rows[0].v_w_i_mps);
}

TEST(ReplayEurocCsv, FormattedImuRowsRoundTripBitExact) {
  const EurocImuRow row{42, {0.1, -1.0 / 3.0, 1e-300}, {9.80665, 5e-324, -123456.789012345678}};
  EurocCsvReport r;
  const auto rows = parse_euroc_imu_csv(format_euroc_imu_row(row), "x.csv", {}, r);
  ASSERT_EQ(rows.size(), 1U);
  EXPECT_EQ(rows[0].gyro_rps, row.gyro_rps);
  EXPECT_EQ(rows[0].accel_mps2, row.accel_mps2);
}

}  // namespace
}  // namespace vio::drivers
