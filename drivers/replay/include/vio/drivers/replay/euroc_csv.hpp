#pragma once
// Parsers for the EuRoC/ASL data.csv files. Tolerant of what real recordings contain: CRLF line
// ends, spaces around fields, `#` header/comment lines and blank lines anywhere. Strict about what
// would silently corrupt a replay: wrong field count, non-numeric or non-finite values, and
// timestamps that do not increase strictly (rejected, or skipped and counted: EurocBadTimestamp). Every error is an EurocFormatError whose message is
// "<file>:<line>: <what was found>; expected <what>".
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "vio/drivers/replay/euroc_rows.hpp"

namespace vio::drivers {

// What a reader does with a row whose timestamp breaks the strict order a replay needs: equal to the
// last accepted one (duplicate), earlier (out of order), or a single forward outlier (a stamp that
// jumps ahead of the rows around it; see below).
enum class EurocBadTimestamp : std::uint8_t {
  reject,  // default: the first such row is an EurocFormatError naming the file and line
  skip,    // the row is skipped and counted in EurocCsvReport, so a faulty recording can be replayed
};

struct EurocCsvOptions {
  EurocBadTimestamp on_bad_timestamp = EurocBadTimestamp::reject;
};

// Forward outlier: row k whose stamp is later than both following rows while those two are still
// after the last accepted row (t_last < t_k+1, t_k+2 < t_k). Dropping row k alone restores the
// order; keeping it would make every row until time catches up with it look out of order. A swap of
// two neighbours (t_k+2 > t_k) is not an outlier: its later row is skipped as out of order instead.
// A lasting forward step of the clock cannot be told from a gap in the data and is left alone.
struct EurocCsvReport {
  std::size_t rows_accepted = 0;
  std::size_t skipped_duplicate = 0;       // timestamp equal to the last accepted one
  std::size_t skipped_non_monotonic = 0;   // timestamp earlier than the last accepted one
  std::size_t skipped_forward_jump = 0;    // a single forward outlier (see above)
  // For each skipped row, in file order, the number of rows accepted before it (non-decreasing), so
  // a replay can count the skipped rows as it passes them.
  std::vector<std::size_t> skipped_before_row;
  std::vector<std::string> warnings;       // one per skipped row, capped at kMaxWarnings
  static constexpr std::size_t kMaxWarnings = 100;
  void warn(std::string message);
  std::size_t skipped() const { return skipped_duplicate + skipped_non_monotonic + skipped_forward_jump; }
};

// `file_name` is used in messages only (e.g. "mav0/imu0/data.csv").
std::vector<EurocImuRow> parse_euroc_imu_csv(std::string_view text, std::string_view file_name,
                                             const EurocCsvOptions& options, EurocCsvReport& report);
std::vector<EurocImageRow> parse_euroc_image_csv(std::string_view text, std::string_view file_name,
                                                 const EurocCsvOptions& options, EurocCsvReport& report);
std::vector<EurocGroundTruthRow> parse_euroc_groundtruth_csv(std::string_view text, std::string_view file_name,
                                                             const EurocCsvOptions& options,
                                                             EurocCsvReport& report);

// Row formatting used by EurocWriter. Doubles are written in the shortest form that reads back to
// the identical bit pattern (std::to_chars), so writer -> reader round trips are exact.
std::string format_euroc_imu_row(const EurocImuRow& row);
std::string format_euroc_image_row(const EurocImageRow& row);
std::string format_euroc_groundtruth_row(const EurocGroundTruthRow& row);

inline constexpr std::string_view kEurocImuCsvHeader =
    "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
    "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]";
inline constexpr std::string_view kEurocImageCsvHeader = "#timestamp [ns],filename";
inline constexpr std::string_view kEurocGroundTruthCsvHeader =
    "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z [], "
    "v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad s^-1], "
    "b_w_RS_S_z [rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], b_a_RS_S_z [m s^-2]";

}  // namespace vio::drivers
