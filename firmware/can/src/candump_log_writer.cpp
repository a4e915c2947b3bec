#include "vio/firmware/candump_log_writer.hpp"

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace vio::firmware {
namespace {

constexpr char hex_digit[] = "0123456789ABCDEF";
constexpr std::size_t stdio_buffer_size = 64 * 1024;

// Appends the decimal digits of v, zero-padded to at least `width`.
std::size_t put_decimal(char* out, std::uint64_t v, std::size_t width) noexcept {
  char tmp[20];
  std::size_t n = 0;
  do {
    tmp[n++] = static_cast<char>('0' + v % 10U);
    v /= 10U;
  } while (v != 0U);
  std::size_t k = 0;
  for (std::size_t pad = n; pad < width; ++pad) out[k++] = '0';
  while (n > 0) out[k++] = tmp[--n];
  return k;
}

std::size_t put_hex(char* out, std::uint64_t v, std::size_t digits) noexcept {
  for (std::size_t k = 0; k < digits; ++k) {
    out[k] = hex_digit[(v >> (4U * (digits - 1U - k))) & 0xFU];
  }
  return digits;
}

}  // namespace

CandumpLogWriter::CandumpLogWriter(const std::string& path, std::string_view iface)
    : path_(path), iface_(iface) {
  if (iface_.empty() || iface_.size() > max_iface_len ||
      iface_.find_first_of(" \t\r\n") != std::string::npos) {
    throw std::invalid_argument("candump log '" + path + "': interface name '" + iface_ +
                                "' must be 1 to 15 characters without white space");
  }
  file_ = std::fopen(path.c_str(), "w");
  if (file_ == nullptr) {
    throw std::runtime_error("candump log '" + path + "': cannot create: " + std::strerror(errno));
  }
  // Our own stdio buffer, allocated now: the first fwrite() would otherwise malloc one.
  stdio_buffer_ = std::make_unique<char[]>(stdio_buffer_size);
  std::setvbuf(file_, stdio_buffer_.get(), _IOFBF, stdio_buffer_size);
}

CandumpLogWriter::~CandumpLogWriter() {
  if (file_ != nullptr) std::fclose(file_);
}

std::size_t CandumpLogWriter::format_line(const hal::CanFrame& f, std::int64_t t_ns, std::string_view iface,
                                          std::span<char> out) noexcept {
  if (!hal::is_valid_can_frame(f) || out.size() < max_line_len || iface.size() > max_iface_len) return 0;
  const std::uint64_t t = t_ns < 0 ? 0U : static_cast<std::uint64_t>(t_ns);
  char* p = out.data();
  std::size_t n = 0;
  p[n++] = '(';
  n += put_decimal(p + n, t / 1000000000U, 10);
  p[n++] = '.';
  n += put_decimal(p + n, (t % 1000000000U) / 1000U, 6);
  p[n++] = ')';
  p[n++] = ' ';
  for (char c : iface) p[n++] = c;
  p[n++] = ' ';
  n += put_hex(p + n, f.id, f.extended ? 8U : 3U);
  p[n++] = '#';
  if (f.fd) {
    p[n++] = '#';
    p[n++] = hex_digit[f.brs ? 1U : 0U];
  }
  for (std::size_t k = 0; k < f.len; ++k) n += put_hex(p + n, f.data[k], 2);
  return n;
}

bool CandumpLogWriter::write(const hal::CanFrame& f, std::int64_t t_ns) noexcept {
  const std::size_t n = format_line(f, t_ns, iface_, std::span<char>(line_, max_line_len));
  if (n == 0) return false;
  line_[n] = '\n';
  if (std::fwrite(line_, 1, n + 1, file_) != n + 1) return false;
  ++lines_;
  return true;
}

bool CandumpLogWriter::flush() noexcept { return std::fflush(file_) == 0 && std::ferror(file_) == 0; }

}  // namespace vio::firmware
