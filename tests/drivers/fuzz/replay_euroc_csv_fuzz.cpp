// Fuzz target: the EuRoC data.csv parsers (IMU, camera, ground truth rows). The first byte picks the
// parser and the out-of-order option; the rest is the file text. Bad input must end in an
// EurocFormatError (never a crash, hang or other exception), and whatever parses must satisfy the
// parser's promises: strictly increasing timestamps, finite values, and an exact round trip through
// the writer's row formatting.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "vio/drivers/replay/euroc_csv.hpp"
#include "vio/drivers/replay/euroc_format_error.hpp"

namespace {

using namespace vio::drivers;

void check(bool ok) {
  if (!ok) std::abort();
}

template <typename Rows>
void check_increasing(const Rows& rows) {
  for (std::size_t k = 1; k < rows.size(); ++k) check(rows[k].t_ns > rows[k - 1].t_ns);
}

void imu(std::string_view text, const EurocCsvOptions& opt) {
  EurocCsvReport report;
  const auto rows = parse_euroc_imu_csv(text, "imu0/data.csv", opt, report);
  check_increasing(rows);
  // Every skipped row is counted once and placed among the accepted rows.
  check(report.rows_accepted == rows.size() && report.skipped_before_row.size() == report.skipped());
  for (std::size_t k = 0; k < report.skipped_before_row.size(); ++k) {
    check(report.skipped_before_row[k] <= rows.size() && (k == 0 || report.skipped_before_row[k] >= report.skipped_before_row[k - 1]));
  }
  std::string again;
  for (const auto& r : rows) {
    for (std::size_t a = 0; a < 3; ++a) check(std::isfinite(r.gyro_rps[a]) && std::isfinite(r.accel_mps2[a]));
    again += format_euroc_imu_row(r);
  }
  EurocCsvReport report2;
  const auto back = parse_euroc_imu_csv(again, "again.csv", {}, report2);
  check(back.size() == rows.size());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    check(back[k].t_ns == rows[k].t_ns && back[k].gyro_rps == rows[k].gyro_rps && back[k].accel_mps2 == rows[k].accel_mps2);
  }
}

void image(std::string_view text, const EurocCsvOptions& opt) {
  EurocCsvReport report;
  const auto rows = parse_euroc_image_csv(text, "cam0/data.csv", opt, report);
  check_increasing(rows);
  for (const auto& r : rows) check(!r.filename.empty() && r.filename.find('/') == std::string::npos);
}

void groundtruth(std::string_view text, const EurocCsvOptions& opt) {
  EurocCsvReport report;
  const auto rows = parse_euroc_groundtruth_csv(text, "gt/data.csv", opt, report);
  check_increasing(rows);
  std::string again;
  for (const auto& r : rows) again += format_euroc_groundtruth_row(r);
  EurocCsvReport report2;
  const auto back = parse_euroc_groundtruth_csv(again, "again.csv", {}, report2);
  check(back.size() == rows.size());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    check(back[k].p_w_i_m == rows[k].p_w_i_m && back[k].q_w_i_xyzw == rows[k].q_w_i_xyzw);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const std::string_view text(reinterpret_cast<const char*>(data + 1), size - 1);
  EurocCsvOptions opt;
  opt.on_bad_timestamp = (data[0] & 0x10U) != 0 ? EurocBadTimestamp::skip : EurocBadTimestamp::reject;
  try {
    switch (data[0] % 3U) {
      case 0: imu(text, opt); break;
      case 1: image(text, opt); break;
      default: groundtruth(text, opt); break;
    }
  } catch (const EurocFormatError& e) {
    check(std::string_view(e.what()).find(':') != std::string_view::npos);  // names the file
  }
  return 0;
}
