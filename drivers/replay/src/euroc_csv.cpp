#include "vio/drivers/replay/euroc_csv.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <string>
#include <system_error>

#include "vio/drivers/replay/euroc_format_error.hpp"

namespace vio::drivers {
namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

// Field text quoted for an error message, shortened so a binary blob cannot flood the log.
std::string quoted(std::string_view field) {
  constexpr std::size_t kMax = 40;
  std::string out = "'";
  for (const char c : field.substr(0, kMax)) {
    const auto u = static_cast<unsigned char>(c);
    out += (u >= 0x20 && u < 0x7f) ? c : '?';
  }
  if (field.size() > kMax) out += "...";
  out += "'";
  return out;
}

std::string where(std::string_view file, std::size_t line) {
  return std::string(file) + ":" + std::to_string(line) + ": ";
}

bool parse_int64(std::string_view s, int64_t& out) {
  const char* end = s.data() + s.size();
  const auto [ptr, ec] = std::from_chars(s.data(), end, out);
  return ec == std::errc() && ptr == end;
}

bool parse_finite_double(std::string_view s, double& out) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);  // from_chars rejects a leading '+'
  if (s.empty() || s.front() == '+') return false;
  const char* end = s.data() + s.size();
  const auto [ptr, ec] = std::from_chars(s.data(), end, out, std::chars_format::general);
  return ec == std::errc() && ptr == end && std::isfinite(out);
}

// One data line split into trimmed fields (no allocation beyond the fixed array).
template <std::size_t N>
struct Fields {
  std::array<std::string_view, N> f{};
  std::size_t count = 0;  // number of fields found (may exceed N; then f holds the first N)
};

template <std::size_t N>
Fields<N> split(std::string_view line) {
  Fields<N> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    const std::string_view field = trim(line.substr(start, comma == std::string_view::npos ? line.size() - start
                                                                                             : comma - start));
    if (out.count < N) out.f[out.count] = field;
    ++out.count;
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

// The data lines of a CSV text (not blank, not starting with '#'), trimmed, with 1-based line numbers.
// Copyable, so a parser can look ahead without moving.
class DataLines {
 public:
  explicit DataLines(std::string_view text) : text_(text) {}
  bool next(std::string_view& line, std::size_t& line_no) {
    while (pos_ < text_.size()) {
      const std::size_t nl = text_.find('\n', pos_);
      const std::string_view raw = text_.substr(pos_, nl == std::string_view::npos ? text_.size() - pos_ : nl - pos_);
      pos_ = nl == std::string_view::npos ? text_.size() : nl + 1;
      ++line_no_;
      const std::string_view trimmed = trim(raw);
      if (trimmed.empty() || trimmed.front() == '#') continue;
      line = trimmed;
      line_no = line_no_;
      return true;
    }
    return false;
  }

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  std::size_t line_no_ = 0;
};

// The timestamp of a data line, if its first field is one.
bool leading_timestamp(std::string_view line, int64_t& t_ns) {
  return parse_int64(trim(line.substr(0, line.find(','))), t_ns) && t_ns >= 0;
}

// Row t_ns (about to be accepted after `last`, if any) is a forward outlier when the next two data
// lines both lie between the last accepted stamp and t_ns (see EurocCsvReport in the header).
// Returns the message describing it, or an empty string.
std::string forward_outlier(DataLines ahead, std::string_view file, std::size_t line_no, int64_t t_ns, bool has_last,
                            int64_t last_t_ns, std::size_t last_line) {
  const auto between = [&](int64_t t) { return t < t_ns && (!has_last || t > last_t_ns); };
  std::string_view line;
  std::size_t n1 = 0, n2 = 0;
  int64_t t1 = 0, t2 = 0;
  if (!ahead.next(line, n1) || !leading_timestamp(line, t1) || !between(t1)) return {};
  if (!ahead.next(line, n2) || !leading_timestamp(line, t2) || !between(t2)) return {};
  std::string what = where(file, line_no) + "timestamp " + std::to_string(t_ns) + " jumps ahead of the rows after it (" +
                     std::to_string(t1) + " on line " + std::to_string(n1) + ", " + std::to_string(t2) + " on line " +
                     std::to_string(n2) + ")";
  if (has_last) {
    what += ", " + std::to_string(t_ns - last_t_ns) + " ns after " + std::to_string(last_t_ns) + " on line " +
            std::to_string(last_line);
  }
  return what + "; expected strictly increasing timestamps";
}

// Walks the data lines, checking field count and timestamp order; `parse_row` fills a Row from the
// fields. Rows with a bad timestamp order are rejected or skipped as options.on_bad_timestamp says.
template <std::size_t N, typename Row, typename ParseRow>
std::vector<Row> parse_rows(std::string_view text, std::string_view file, std::string_view expected_fields,
                            const EurocCsvOptions& options, EurocCsvReport& report, ParseRow parse_row) {
  std::vector<Row> rows;
  std::size_t last_line = 0;
  int64_t last_t_ns = 0;
  DataLines lines(text);
  std::string_view line;
  std::size_t line_no = 0;
  const auto skip_or_throw = [&](const std::string& what, std::size_t& counter) {
    if (options.on_bad_timestamp == EurocBadTimestamp::reject) throw EurocFormatError(what);
    ++counter;
    report.skipped_before_row.push_back(rows.size());
    report.warn(what + " (row skipped)");
  };
  while (lines.next(line, line_no)) {
    const Fields<N> fields = split<N>(line);
    if (fields.count != N) {
      throw EurocFormatError(where(file, line_no) + "found " + std::to_string(fields.count) +
                             " comma-separated field(s); expected " + std::to_string(N) + " (" +
                             std::string(expected_fields) + ")");
    }
    int64_t t_ns = 0;
    if (!parse_int64(fields.f[0], t_ns) || t_ns < 0) {
      throw EurocFormatError(where(file, line_no) + "timestamp " + quoted(fields.f[0]) +
                             " is not valid; expected a non-negative integer number of nanoseconds");
    }
    const bool has_last = last_line != 0;
    if (has_last && t_ns <= last_t_ns) {
      const bool duplicate = t_ns == last_t_ns;
      const std::string what = where(file, line_no) +
                               (duplicate ? "duplicate timestamp " + std::to_string(t_ns) + " (also on line " +
                                                std::to_string(last_line) + ")"
                                          : "timestamp " + std::to_string(t_ns) + " is earlier than " +
                                                std::to_string(last_t_ns) + " on line " +
                                                std::to_string(last_line)) +
                               "; expected strictly increasing timestamps";
      skip_or_throw(what, duplicate ? report.skipped_duplicate : report.skipped_non_monotonic);
      continue;
    }
    if (const std::string jump = forward_outlier(lines, file, line_no, t_ns, has_last, last_t_ns, last_line);
        !jump.empty()) {
      skip_or_throw(jump, report.skipped_forward_jump);
      continue;
    }
    Row row;
    row.t_ns = t_ns;
    parse_row(fields, row, line_no);
    rows.push_back(std::move(row));
    last_t_ns = t_ns;
    last_line = line_no;
    ++report.rows_accepted;
  }
  return rows;
}

template <std::size_t N>
double number_field(const Fields<N>& fields, std::size_t i, std::string_view name, std::string_view file,
                    std::size_t line_no) {
  double v = 0.0;
  if (!parse_finite_double(fields.f[i], v)) {
    throw EurocFormatError(where(file, line_no) + "field " + std::to_string(i + 1) + " (" + std::string(name) +
                           ") is " + quoted(fields.f[i]) + "; expected a finite decimal number");
  }
  return v;
}

void append_double(std::string& out, double v) {
  std::array<char, 32> buf{};
  const auto [ptr, ec] = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  (void)ec;  // 32 chars always suffice for the shortest round-trip form of a double
  out.append(buf.data(), ptr);
}

}  // namespace

void EurocCsvReport::warn(std::string message) {
  if (warnings.size() < kMaxWarnings) warnings.push_back(std::move(message));
}

std::vector<EurocImuRow> parse_euroc_imu_csv(std::string_view text, std::string_view file_name,
                                             const EurocCsvOptions& options, EurocCsvReport& report) {
  static constexpr std::array<std::string_view, 7> kNames = {
      "timestamp [ns]",       "w_RS_S_x [rad s^-1]", "w_RS_S_y [rad s^-1]", "w_RS_S_z [rad s^-1]",
      "a_RS_S_x [m s^-2]", "a_RS_S_y [m s^-2]",   "a_RS_S_z [m s^-2]"};
  return parse_rows<7, EurocImuRow>(
      text, file_name, "timestamp [ns], 3 angular rates [rad/s], 3 accelerations [m/s^2]", options, report,
      [&](const Fields<7>& f, EurocImuRow& row, std::size_t line_no) {
        for (std::size_t k = 0; k < 3; ++k) {
          row.gyro_rps[k] = number_field(f, 1 + k, kNames[1 + k], file_name, line_no);
          row.accel_mps2[k] = number_field(f, 4 + k, kNames[4 + k], file_name, line_no);
        }
      });
}

std::vector<EurocImageRow> parse_euroc_image_csv(std::string_view text, std::string_view file_name,
                                                 const EurocCsvOptions& options, EurocCsvReport& report) {
  return parse_rows<2, EurocImageRow>(
      text, file_name, "timestamp [ns], filename", options, report,
      [&](const Fields<2>& f, EurocImageRow& row, std::size_t line_no) {
        const std::string_view name = f.f[1];
        // The image must sit in camN/data/ itself: refuse anything that could leave that folder.
        const bool bad = name.empty() || name.front() == '/' || name.find("..") != std::string_view::npos ||
                         name.find('/') != std::string_view::npos || name.find('\\') != std::string_view::npos ||
                         name.find('\0') != std::string_view::npos;
        if (bad) {
          throw EurocFormatError(where(file_name, line_no) + "filename " + quoted(name) +
                                 " is not valid; expected a plain file name inside the data/ folder");
        }
        row.filename = std::string(name);
      });
}

std::vector<EurocGroundTruthRow> parse_euroc_groundtruth_csv(std::string_view text, std::string_view file_name,
                                                             const EurocCsvOptions& options,
                                                             EurocCsvReport& report) {
  static constexpr std::array<std::string_view, 17> kNames = {
      "timestamp [ns]",     "p_RS_R_x [m]",       "p_RS_R_y [m]",       "p_RS_R_z [m]",
      "q_RS_w",             "q_RS_x",             "q_RS_y",             "q_RS_z",
      "v_RS_R_x [m s^-1]",  "v_RS_R_y [m s^-1]",  "v_RS_R_z [m s^-1]",  "b_w_RS_S_x [rad s^-1]",
      "b_w_RS_S_y [rad s^-1]", "b_w_RS_S_z [rad s^-1]", "b_a_RS_S_x [m s^-2]", "b_a_RS_S_y [m s^-2]",
      "b_a_RS_S_z [m s^-2]"};
  return parse_rows<17, EurocGroundTruthRow>(
      text, file_name, "timestamp [ns], p xyz [m], q wxyz, v xyz [m/s], gyro bias xyz [rad/s], accel bias xyz [m/s^2]",
      options, report, [&](const Fields<17>& f, EurocGroundTruthRow& row, std::size_t line_no) {
        std::array<double, 16> v{};
        for (std::size_t k = 0; k < 16; ++k) v[k] = number_field(f, 1 + k, kNames[1 + k], file_name, line_no);
        row.p_w_i_m = {v[0], v[1], v[2]};
        row.q_w_i_xyzw = {v[4], v[5], v[6], v[3]};  // file order is w x y z
        row.v_w_i_mps = {v[7], v[8], v[9]};
        row.gyro_bias_rps = {v[10], v[11], v[12]};
        row.accel_bias_mps2 = {v[13], v[14], v[15]};
      });
}

std::string format_euroc_imu_row(const EurocImuRow& row) {
  std::string out = std::to_string(row.t_ns);
  for (const double v : row.gyro_rps) { out += ','; append_double(out, v); }
  for (const double v : row.accel_mps2) { out += ','; append_double(out, v); }
  out += '\n';
  return out;
}

std::string format_euroc_image_row(const EurocImageRow& row) {
  return std::to_string(row.t_ns) + "," + row.filename + "\n";
}

std::string format_euroc_groundtruth_row(const EurocGroundTruthRow& row) {
  std::string out = std::to_string(row.t_ns);
  const auto put = [&out](double v) { out += ','; append_double(out, v); };
  for (const double v : row.p_w_i_m) put(v);
  put(row.q_w_i_xyzw[3]);
  put(row.q_w_i_xyzw[0]);
  put(row.q_w_i_xyzw[1]);
  put(row.q_w_i_xyzw[2]);
  for (const double v : row.v_w_i_mps) put(v);
  for (const double v : row.gyro_bias_rps) put(v);
  for (const double v : row.accel_bias_mps2) put(v);
  out += '\n';
  return out;
}

}  // namespace vio::drivers
