#include "vio/firmware/candump_log_reader.hpp"

#include <cstdint>
#include <fstream>
#include <limits>
#include <sstream>

namespace vio::firmware {
namespace {

constexpr std::uint32_t kCanErrFlag = 0x20000000U;  // linux/can.h CAN_ERR_FLAG, as candump prints it

int hex_digit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r'; }

std::string shown(std::string_view s) {
  constexpr std::size_t kMax = 60;
  return "'" + std::string(s.substr(0, kMax)) + (s.size() > kMax ? "...'" : "'");
}

class LineParser {
 public:
  LineParser(std::string_view file, std::size_t line) : file_(file), line_(line) {}

  [[noreturn]] void fail(const std::string& found, const std::string& expected) const {
    throw CandumpLogError(std::string(file_) + ":" + std::to_string(line_) + ": " + found + "; expected " + expected);
  }

  // "(SEC.FRAC)" -> ns.
  std::int64_t time_stamp(std::string_view tok) const {
    const std::string what = "a time stamp '(seconds.fraction)' as candump -l writes it, e.g. '(1700000000.123456)'";
    if (tok.size() < 3 || tok.front() != '(' || tok.back() != ')') fail("time stamp " + shown(tok), what);
    const std::string_view body = tok.substr(1, tok.size() - 2);
    const std::size_t dot = body.find('.');
    const std::string_view sec = body.substr(0, dot);
    const std::string_view frac = dot == std::string_view::npos ? std::string_view{} : body.substr(dot + 1);
    if (sec.empty() || (dot != std::string_view::npos && frac.empty())) fail("time stamp " + shown(tok), what);
    std::int64_t s = 0;
    constexpr std::int64_t kMaxSeconds = std::numeric_limits<std::int64_t>::max() / 1'000'000'000 - 1;
    for (char c : sec) {
      if (c < '0' || c > '9') fail("time stamp " + shown(tok), what);
      s = s * 10 + (c - '0');
      if (s > kMaxSeconds) fail("time stamp " + shown(tok) + " (too large for ns in 64 bits)", what);
    }
    std::int64_t ns = 0;
    std::int64_t scale = 100'000'000;
    for (char c : frac) {
      if (c < '0' || c > '9') fail("time stamp " + shown(tok), what);
      ns += (c - '0') * scale;  // digits past the 9th (below 1 ns) count as 0
      scale /= 10;
    }
    return s * 1'000'000'000 + ns;
  }

  // "ID#DATA", "ID#R...", "ID##FDATA". Returns false for a frame that is skipped (remote, error).
  bool frame(std::string_view tok, hal::CanFrame& f) const {
    const std::string what =
        "a frame 'ID#DATA' (3 hex digits for an 11-bit id, 8 for a 29-bit one, up to 8 data bytes as hex pairs) or "
        "'ID##FDATA' (CAN FD: a flags digit, up to 64 bytes)";
    const std::size_t hash = tok.find('#');
    if (hash == std::string_view::npos) fail("frame " + shown(tok) + " without '#'", what);
    const std::string_view id = tok.substr(0, hash);
    if (id.size() != 3 && id.size() != 8) {
      fail("identifier '" + std::string(id) + "' of " + std::to_string(id.size()) + " hex digits", what);
    }
    std::uint32_t v = 0;
    for (char c : id) {
      const int d = hex_digit(c);
      if (d < 0) fail("identifier '" + std::string(id) + "' (not hex)", what);
      v = (v << 4) | static_cast<std::uint32_t>(d);
    }
    f = hal::CanFrame{};
    f.extended = id.size() == 8;
    if (f.extended && (v & kCanErrFlag) != 0) return false;  // an error frame: skipped
    if (f.extended && v > hal::can_ext_id_max) fail("identifier '" + std::string(id) + "' beyond 29 bits", what);
    if (!f.extended && v > hal::can_std_id_max) fail("identifier '" + std::string(id) + "' beyond 11 bits", what);
    f.id = v;
    std::string_view data = tok.substr(hash + 1);
    if (!data.empty() && data.front() == '#') {
      f.fd = true;
      data.remove_prefix(1);
      const int flags = data.empty() ? -1 : hex_digit(data.front());
      if (flags < 0) fail("CAN FD frame " + shown(tok) + " without its flags digit after '##'", what);
      f.brs = (flags & 0x1) != 0;
      data.remove_prefix(1);
    } else if (!data.empty() && (data.front() == 'R' || data.front() == 'r')) {
      return false;  // a remote request: no data
    }
    std::size_t n = 0;
    const std::size_t max = f.fd ? hal::can_fd_len_max : hal::can_classic_len_max;
    for (std::size_t k = 0; k < data.size();) {
      if (data[k] == '.') {  // lib.c accepts '.' between bytes
        ++k;
        continue;
      }
      const int hi = hex_digit(data[k]);
      const int lo = k + 1 < data.size() ? hex_digit(data[k + 1]) : -1;
      if (hi < 0 || lo < 0) fail("data '" + std::string(data) + "' (not whole hex pairs)", what);
      if (n >= max) fail("data '" + std::string(data) + "' longer than " + std::to_string(max) + " bytes", what);
      f.data[n++] = static_cast<std::uint8_t>((hi << 4) | lo);
      k += 2;
    }
    f.len = static_cast<std::uint8_t>(n);
    if (!hal::is_valid_can_len(n, f.fd)) {
      fail("CAN FD payload of " + std::to_string(n) + " bytes", "one of 0..8, 12, 16, 20, 24, 32, 48, 64 bytes");
    }
    return true;
  }

 private:
  std::string_view file_;
  std::size_t line_;
};

}  // namespace

CandumpLog parse_candump_log(std::string_view text, std::string_view file_name) {
  CandumpLog log;
  std::size_t line_no = 0;
  std::int64_t last_t_ns = std::numeric_limits<std::int64_t>::min();
  std::size_t last_line = 0;
  while (!text.empty()) {
    const std::size_t end = text.find('\n');
    std::string_view line = text.substr(0, end);
    text = end == std::string_view::npos ? std::string_view{} : text.substr(end + 1);
    ++line_no;
    // Tokens separated by white space: time stamp, interface, frame.
    std::string_view tok[4];
    std::size_t n = 0;
    for (std::size_t k = 0; k < line.size();) {
      while (k < line.size() && is_space(line[k])) ++k;
      if (k >= line.size()) break;
      const std::size_t start = k;
      while (k < line.size() && !is_space(line[k])) ++k;
      if (n < 4) tok[n] = line.substr(start, k - start);
      ++n;
    }
    if (n == 0) continue;
    const LineParser p(file_name, line_no);
    if (n != 3) {
      p.fail(std::to_string(n) + " fields in " + shown(line),
             "3: '(seconds.fraction) interface frame', e.g. '(1700000000.123456) can0 320#0105'");
    }
    const std::int64_t t_ns = p.time_stamp(tok[0]);
    if (t_ns < last_t_ns) {
      p.fail("time stamp " + std::string(tok[0]) + " earlier than the one on line " + std::to_string(last_line),
             "time stamps that do not decrease (reception order)");
    }
    last_t_ns = t_ns;
    last_line = line_no;
    hal::CanFrame f;
    if (!p.frame(tok[2], f)) {
      ++log.skipped;
      continue;
    }
    f.t_ns = t_ns;
    log.frames.push_back(f);
  }
  return log;
}

CandumpLog read_candump_log(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CandumpLogError(path + ": cannot be opened; expected a readable candump -l log");
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad()) throw CandumpLogError(path + ": read failed; expected a readable candump -l log");
  return parse_candump_log(s.str(), path);
}

}  // namespace vio::firmware
