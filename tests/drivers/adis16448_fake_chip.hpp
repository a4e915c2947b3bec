#pragma once
// FakeAdis16448Chip: a scripted ADIS16448 behind the SpiDevice seam for host tests. 16-bit
// registers with their reset values, the pipelined read protocol (a frame's answer comes in the
// next frame), byte writes, the software reset (busy, answering zeros, for 60 ms), the internal
// self-test, the burst (with the CRC when MSC_CTRL bit 4 is set and the chip is a BMLZ), and
// output registers updated on manual time (FakeClock) at 819.2 / 2^D Hz: sample k is taken at
// host time anchor + k * period / (1 + clock_ppm), with one data-ready edge per sample when edges
// are scripted. Faults: failed transfers, a wrong PROD_ID, a register that ignores writes, an
// AMLZ without the CRC, self-test failures, a brown-out (registers back to defaults behind the
// driver's back), corrupted / all-zero / all-one bursts.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <numbers>
#include <span>
#include <string>

#include "vio/drivers/fake_clock.hpp"
#include "vio/drivers/fake_gpio_edges.hpp"
#include "vio/drivers/spi_imu/adis16448_burst.hpp"
#include "vio/drivers/spi_imu/adis16448_registers.hpp"
#include "vio/drivers/spi_imu/spi_device.hpp"

namespace vio::drivers::test {

namespace ar = adis16448;

class FakeAdis16448Chip {
 public:
  explicit FakeAdis16448Chip(FakeClock& clock) : clock_(clock) {
    reset_registers();
    busy_until_ns_ = 0;  // powered up long ago
    resets = 0;
  }

  // Physical truth for sample k (chip axes, raw counts).
  std::function<Adis16448RawFrame(std::uint64_t k)> pattern = [](std::uint64_t k) {
    Adis16448RawFrame f;
    f.accel = {0, 0, 1200};  // 1200 * 0.833 mg = 0.9996 g on z
    const double w = 2000.0 * std::sin(2.0 * std::numbers::pi * static_cast<double>(k % 64) / 64.0);
    f.gyro = {5, 0, static_cast<std::int16_t>(std::lround(w))};
    f.mag = {100, -200, 300};
    f.baro = 50650;  // 1013 mbar
    f.temp = 0;      // 31 degC
    return f;
  };

  double clock_ppm = 0.0;                 // sample clock rate error (+: fast)
  std::int64_t edge_latency_ns = 5'000;   // data-ready edge stamp after the sample instant
  std::int64_t edge_jitter_ns = 0;        // + a pseudo-random 0..jitter on each edge
  FakeGpioEdges* edges = nullptr;         // when set, script_edges_until() scripts one edge per sample

  // Faults.
  int fail_transfers = 0;
  hal::IoStatus fail_status = hal::IoStatus::io_error;
  std::uint16_t prod_id = ar::kProdId;
  int stuck_reg = -1;                     // even address whose writes are ignored
  bool has_crc = true;                    // BMLZ; false: an AMLZ (MSC_CTRL bit 4 does not exist)
  std::uint16_t self_test_diag = 0;       // DIAG_STAT after the self-test (bit 5 added when nonzero)
  int corrupt_bursts = 0;                 // the next n bursts have a gyro bit flipped after the CRC
  int zero_bursts = 0;                    // ... read all zeros (MISO stuck low)
  int ones_bursts = 0;                    // ... read all ones
  // The next burst answers these bytes instead (from byte 2 on; the fuzzer's arbitrary frames).
  void inject_burst(std::span<const std::uint8_t> b) {
    injected_n_ = std::min(b.size(), injected_.size());
    std::copy_n(b.begin(), injected_n_, injected_.begin());
    inject_ = true;
  }
  std::uint64_t transfers = 0;
  std::uint64_t bursts = 0;
  std::uint64_t resets = 0;               // software resets and brown-outs
  std::uint64_t self_tests = 0;

  void self_reset() {  // brown-out: the driver is not told
    reset_registers();
    busy_until_ns_ = clock_.now_ns();  // answers at once (it happened a while ago)
  }
  [[nodiscard]] std::uint16_t reg(std::uint8_t r) const { return regs_[r / 2]; }
  void set_reg(std::uint8_t r, std::uint16_t v) {
    regs_[r / 2] = v;
    if (r == ar::SMPL_PRD) reanchor();
  }
  [[nodiscard]] std::int64_t period_ns() const {
    const unsigned d = (regs_[ar::SMPL_PRD / 2] & ar::SMPL_PRD_D_MASK) >> ar::SMPL_PRD_D_SHIFT;
    return std::llround(1e9 * static_cast<double>(1U << d) / ar::kInternalRateHz);
  }
  // Host instant of sample k.
  [[nodiscard]] std::int64_t sample_t_ns(std::uint64_t k) const {
    const double dk = static_cast<double>(k) - static_cast<double>(anchor_k_);
    const unsigned d = (regs_[ar::SMPL_PRD / 2] & ar::SMPL_PRD_D_MASK) >> ar::SMPL_PRD_D_SHIFT;
    const double period = 1e9 * static_cast<double>(1U << d) / ar::kInternalRateHz;
    return anchor_t_ns_ + std::llround(dk * period / (1.0 + clock_ppm * 1e-6));
  }
  // The newest sample at the current time (the output registers' contents).
  [[nodiscard]] std::uint64_t current_k() const {
    const std::int64_t now = clock_.now_ns();
    // Before the first sample of a new grid the registers still hold the last one of the old
    // grid (numbered anchor - 1: taken about when the grid changed).
    if (now < sample_t_ns(anchor_k_)) return anchor_k_ - 1;
    const double period = static_cast<double>(sample_t_ns(anchor_k_ + 1000000) - sample_t_ns(anchor_k_)) / 1e6;
    auto k = anchor_k_ + static_cast<std::uint64_t>(static_cast<double>(now - anchor_t_ns_) / period);
    while (k > anchor_k_ && sample_t_ns(k) > now) --k;
    while (sample_t_ns(k + 1) <= now) ++k;
    return k;
  }
  // Scripts the data-ready edges of every sample up to t_ns (call after start, before reading).
  void script_edges_until(std::int64_t t_ns) {
    if (next_edge_k_ < anchor_k_) next_edge_k_ = anchor_k_;
    while (edges != nullptr && sample_t_ns(next_edge_k_) + edge_latency_ns <= t_ns) {
      std::int64_t jitter = 0;
      if (edge_jitter_ns > 0) {
        rng_ = rng_ * 6364136223846793005ULL + 1442695040888963407ULL;
        jitter = static_cast<std::int64_t>((rng_ >> 33) % static_cast<std::uint64_t>(edge_jitter_ns));
      }
      edges->script_edge(sample_t_ns(next_edge_k_) + edge_latency_ns + jitter, 0, true);
      ++next_edge_k_;
    }
  }

  hal::IoStatus transfer(std::span<const std::uint8_t> tx, std::span<std::uint8_t> rx) {
    ++transfers;
    if (tx.size() != rx.size() || tx.empty() || tx.size() % 2 != 0) return hal::IoStatus::bad_data;
    if (fail_transfers > 0) {
      --fail_transfers;
      return fail_status;
    }
    std::fill(rx.begin(), rx.end(), std::uint8_t{0});
    if (clock_.now_ns() < busy_until_ns_) return hal::IoStatus::ok;  // in reset: DOUT low, DIN ignored
    const auto word = static_cast<std::uint16_t>((tx[0] << 8) | tx[1]);
    rx[0] = static_cast<std::uint8_t>(latched_ >> 8);
    rx[1] = static_cast<std::uint8_t>(latched_ & 0xFF);
    latched_ = 0;
    if (tx.size() > 2) {
      if (word == ar::kBurstCommand) burst(rx);
      return hal::IoStatus::ok;
    }
    if ((tx[0] & ar::kWriteFlag) != 0) {
      write_byte(static_cast<std::uint8_t>(tx[0] & 0x7F), tx[1]);
    } else {
      latched_ = read16(static_cast<std::uint8_t>(tx[0] & 0x7E));
    }
    return hal::IoStatus::ok;
  }

 private:
  void reset_registers() {
    regs_.fill(0);
    regs_[ar::MSC_CTRL / 2] = ar::MSC_CTRL_RESET;
    regs_[ar::SMPL_PRD / 2] = ar::SMPL_PRD_RESET;
    regs_[ar::SENS_AVG / 2] = ar::SENS_AVG_RESET;
    diag_ = 0;
    latched_ = 0;
    busy_until_ns_ = clock_.now_ns() + 60'000'000;
    self_test_until_ns_ = 0;
    reanchor();
    ++resets;
  }
  void reanchor() {
    anchor_k_ = next_free_k_ + 1;
    anchor_t_ns_ = std::max(clock_.now_ns(), busy_until_ns_) + period_ns();
    next_free_k_ = anchor_k_ + 100'000'000;  // sample numbers of a new grid never repeat
    next_edge_k_ = anchor_k_;
  }
  [[nodiscard]] bool crc_on() const { return has_crc && (regs_[ar::MSC_CTRL / 2] & ar::MSC_CTRL_BURST_CRC) != 0; }
  [[nodiscard]] std::uint16_t read16(std::uint8_t addr) {
    finish_self_test();
    if (addr == ar::PROD_ID) return prod_id;
    if (addr == ar::DIAG_STAT) {
      const std::uint16_t v = diag_;
      diag_ = 0;  // error flags clear when read
      return v;
    }
    if (addr >= ar::XGYRO_OUT && addr <= ar::TEMP_OUT) {
      const Adis16448RawFrame f = pattern(current_k());
      const std::uint16_t w[] = {static_cast<std::uint16_t>(f.gyro[0]), static_cast<std::uint16_t>(f.gyro[1]),
                                 static_cast<std::uint16_t>(f.gyro[2]), static_cast<std::uint16_t>(f.accel[0]),
                                 static_cast<std::uint16_t>(f.accel[1]), static_cast<std::uint16_t>(f.accel[2]),
                                 static_cast<std::uint16_t>(f.mag[0]),   static_cast<std::uint16_t>(f.mag[1]),
                                 static_cast<std::uint16_t>(f.mag[2]),   f.baro, f.temp};
      return w[(addr - ar::XGYRO_OUT) / 2];
    }
    return regs_[addr / 2];
  }
  void finish_self_test() {
    if (self_test_until_ns_ != 0 && clock_.now_ns() >= self_test_until_ns_) {
      self_test_until_ns_ = 0;
      regs_[ar::MSC_CTRL / 2] &= static_cast<std::uint16_t>(~ar::MSC_CTRL_SELF_TEST);
      diag_ = static_cast<std::uint16_t>(diag_ | self_test_diag | (self_test_diag != 0 ? ar::DIAG_SELF_TEST_FAIL : 0));
    }
  }
  void write_byte(std::uint8_t addr, std::uint8_t v) {
    const std::uint8_t even = addr & 0x7E;
    if (even == ar::GLOB_CMD) {
      if ((addr & 1) == 0 && (v & ar::GLOB_CMD_SOFTWARE_RESET) != 0) reset_registers();
      return;
    }
    if (static_cast<int>(even) == stuck_reg) return;
    if (even == ar::PROD_ID || even == ar::DIAG_STAT || even < ar::GPIO_CTRL) return;  // read-only
    std::uint16_t& r = regs_[even / 2];
    const std::uint16_t before = r;
    r = (addr & 1) != 0 ? static_cast<std::uint16_t>((r & 0x00FF) | (v << 8))
                        : static_cast<std::uint16_t>((r & 0xFF00) | v);
    if (even == ar::MSC_CTRL) {
      if (!has_crc) r &= static_cast<std::uint16_t>(~ar::MSC_CTRL_BURST_CRC);
      if ((r & ar::MSC_CTRL_SELF_TEST) != 0 && (before & ar::MSC_CTRL_SELF_TEST) == 0) {
        self_test_until_ns_ = clock_.now_ns() + ar::kSelfTestNs;
        ++self_tests;
      }
    }
    if (even == ar::SMPL_PRD && ((before ^ r) & (ar::SMPL_PRD_D_MASK | ar::SMPL_PRD_INTERNAL_CLOCK)) != 0) reanchor();
  }
  void burst(std::span<std::uint8_t> rx) {
    ++bursts;
    finish_self_test();
    Adis16448RawFrame f = pattern(current_k());
    f.diag_stat = diag_;
    diag_ = 0;
    std::array<std::uint8_t, ar::kBurstBytesMax> b{};
    encode_adis16448_burst(f, crc_on(), b);
    const std::size_t n = std::min(rx.size(), adis16448_burst_bytes(crc_on()));
    for (std::size_t i = 2; i < n; ++i) rx[i] = b[i];
    if (inject_) {
      inject_ = false;
      for (std::size_t i = 2; i < rx.size() && i < injected_n_; ++i) rx[i] = injected_[i];
    } else if (corrupt_bursts > 0) {
      --corrupt_bursts;
      rx[5] ^= 0x10;  // XGYRO_OUT bit 4 (rx[2..4) is DIAG_STAT, rx[4..6) XGYRO_OUT)
    } else if (zero_bursts > 0) {
      --zero_bursts;
      std::fill(rx.begin(), rx.end(), std::uint8_t{0});
    } else if (ones_bursts > 0) {
      --ones_bursts;
      std::fill(rx.begin(), rx.end(), std::uint8_t{0xFF});
    }
  }

  FakeClock& clock_;
  std::array<std::uint16_t, 64> regs_{};
  std::uint16_t diag_ = 0;
  std::uint16_t latched_ = 0;
  std::int64_t busy_until_ns_ = 0;
  std::int64_t self_test_until_ns_ = 0;
  std::uint64_t anchor_k_ = 0;
  std::int64_t anchor_t_ns_ = 0;
  std::uint64_t next_free_k_ = 0;
  std::uint64_t next_edge_k_ = 0;
  std::uint64_t rng_ = 0x9E3779B97F4A7C15ULL;
  bool inject_ = false;
  std::array<std::uint8_t, ar::kBurstBytesMax> injected_{};
  std::size_t injected_n_ = 0;
};

// The driver owns its SpiDevice; the test keeps the chip. Records the stall asked between frames.
class FakeAdis16448Link final : public SpiDevice {
 public:
  explicit FakeAdis16448Link(FakeAdis16448Chip& chip) : chip_(chip) {}
  hal::IoStatus transfer(std::span<const std::uint8_t> tx, std::span<std::uint8_t> rx) noexcept override {
    return chip_.transfer(tx, rx);
  }
  hal::IoStatus transfer_frames(std::span<const std::uint8_t> tx, std::span<std::uint8_t> rx, std::size_t frame_bytes,
                                std::uint32_t stall_us) noexcept override {
    min_stall_us = std::min(min_stall_us, stall_us);
    if (frame_bytes != 2) odd_frames = true;
    return SpiDevice::transfer_frames(tx, rx, frame_bytes, stall_us);
  }
  [[nodiscard]] const std::string& name() const noexcept override { return name_; }

  std::uint32_t min_stall_us = 1000;
  bool odd_frames = false;

 private:
  FakeAdis16448Chip& chip_;
  std::string name_ = "/dev/spidev-fake";
};

}  // namespace vio::drivers::test
