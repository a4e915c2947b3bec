#pragma once
// FakeIcm42688Chip: a scripted ICM-42688-P behind the SpiDevice seam for host tests. A register
// file with the reset values of DS-000347 section 14, banks, soft reset, FIFO_COUNT/FIFO_DATA
// with stop-on-full, and packets generated lazily on manual time (FakeClock) at the configured
// ODR: sample k is taken at host time k * period / (1 + clock_ppm), its time stamp is the
// device clock (us since the last reset, running clock_ppm fast) at that instant. Faults:
// failed transfers, a wrong WHO_AM_I, a register that ignores writes, a self-reset (registers
// back to defaults behind the driver's back), garbage bytes injected into the FIFO.
#include <cmath>
#include <cstdint>
#include <functional>
#include <numbers>
#include <span>
#include <string>

#include "vio/drivers/fake_clock.hpp"
#include "vio/drivers/fake_gpio_edges.hpp"
#include "vio/drivers/spi_imu/icm42688_fifo.hpp"
#include "vio/drivers/spi_imu/icm42688_registers.hpp"
#include "vio/drivers/spi_imu/spi_device.hpp"

namespace vio::drivers::test {

namespace ir = icm42688;

class FakeIcm42688Chip {
 public:
  explicit FakeIcm42688Chip(FakeClock& clock) : clock_(clock) { reset_registers(); }

  // Physical truth for sample k (chip axes, raw counts at the configured full scale).
  std::function<Icm42688RawPacket(std::uint64_t k, std::uint8_t gyro_fs_sel, std::uint8_t accel_fs_sel)> pattern =
      [](std::uint64_t k, std::uint8_t gfs, std::uint8_t afs) {
        Icm42688RawPacket p;
        p.header = ir::FIFO_HEADER_ACCEL | ir::FIFO_HEADER_GYRO | ir::FIFO_HEADER_TMST_ODR;
        p.accel = {0, 0, static_cast<std::int16_t>(2048 << afs)};  // +1 g on z
        const double w = 8192.0 * std::sin(2.0 * std::numbers::pi * static_cast<double>(k % 50) / 50.0);
        p.gyro = {static_cast<std::int16_t>(16 << gfs), 0, static_cast<std::int16_t>(std::lround(w))};
        p.temperature = 10;  // 25 + 10 / 2.07 = 29.83 degC
        return p;
      };

  double clock_ppm = 0.0;           // device clock rate error
  std::int64_t edge_latency_ns = 20'000;  // data-ready edge after the sample instant
  FakeGpioEdges* edges = nullptr;   // when set, one rising edge per sample is scripted

  // Faults.
  int fail_transfers = 0;                       // the next n transfers fail with fail_status
  hal::IoStatus fail_status = hal::IoStatus::io_error;
  int who_am_i = ir::kWhoAmIValue;
  int stuck_reg = -1;                           // bank-0 register that ignores writes
  std::int64_t count_read_delay_ns = 0;         // a FIFO_COUNT read returns this late (preemption)
  std::uint64_t transfers = 0;
  std::uint64_t resets = 0;

  void self_reset() {  // brown-out: the driver is not told
    generate();
    reset_registers();
  }
  void inject_fifo_bytes(std::span<const std::uint8_t> b) {
    generate();
    for (const std::uint8_t v : b) fifo_.push(v);
  }
  [[nodiscard]] std::uint8_t reg(std::uint8_t bank, std::uint8_t r) const { return regs_[bank][r]; }
  void set_reg(std::uint8_t bank, std::uint8_t r, std::uint8_t v) {
    generate();
    write_reg(bank, r, v);
  }
  [[nodiscard]] std::size_t fifo_bytes() {
    generate();
    return fifo_.size();
  }
  [[nodiscard]] std::int64_t period_ns() const {
    const std::uint8_t code = regs_[0][ir::GYRO_CONFIG0] & 0x0F;
    for (const auto& c : ir::kOdrCodes) {
      if (c.code == code) return 1'000'000'000 / static_cast<std::int64_t>(c.hz);
    }
    return 1'000'000;  // 1 kHz default
  }
  // Host instant of sample k (on the manual clock).
  // (The grid restarts at a reset or an ODR change: samples from anchor_k_ on.)
  [[nodiscard]] std::int64_t sample_t_ns(std::uint64_t k) const {
    return anchor_t_ns_ + std::llround(static_cast<double>(k - anchor_k_) * static_cast<double>(period_ns()) /
                                       (1.0 + clock_ppm * 1e-6));
  }
  // Scripts the data-ready edges of every sample up to t_ns (call before reading in edge mode).
  void script_edges_until(std::int64_t t_ns) {
    while (edges != nullptr && sample_t_ns(next_edge_k_) + edge_latency_ns <= t_ns) {
      edges->script_edge(sample_t_ns(next_edge_k_) + edge_latency_ns, 0, true);
      ++next_edge_k_;
    }
  }
  // Samples generated since start, for truth lookups: sample index from its host time.
  [[nodiscard]] std::uint64_t next_k() const { return next_k_; }

  hal::IoStatus transfer(std::span<const std::uint8_t> tx, std::span<std::uint8_t> rx) {
    ++transfers;
    if (tx.size() != rx.size() || tx.empty()) return hal::IoStatus::bad_data;
    if (fail_transfers > 0) {
      --fail_transfers;
      return fail_status;
    }
    generate();
    const bool read = (tx[0] & ir::kReadFlag) != 0;
    std::uint8_t addr = tx[0] & 0x7F;
    rx[0] = 0;
    for (std::size_t i = 1; i < tx.size(); ++i) {
      const std::uint8_t bank = addr == ir::REG_BANK_SEL ? 0 : bank_;
      if (read) {
        rx[i] = read_reg(bank, addr, i == 1);
      } else {
        rx[i] = 0;
        write_reg(bank, addr, tx[i]);
      }
      if (!(bank == 0 && addr == ir::FIFO_DATA)) addr = static_cast<std::uint8_t>((addr + 1) & 0x7F);
    }
    if (read && (tx[0] & 0x7F) == ir::FIFO_COUNTH && bank_ == 0) clock_.advance_ns(count_read_delay_ns);
    return hal::IoStatus::ok;
  }

 private:
  void reset_registers() {
    for (auto& b : regs_) b.fill(0);
    regs_[0][ir::GYRO_CONFIG0] = 0x06;
    regs_[0][ir::ACCEL_CONFIG0] = 0x06;
    regs_[0][ir::TMST_CONFIG] = 0x23;
    regs_[0][ir::INTF_CONFIG0] = 0x30;
    regs_[0][ir::INTF_CONFIG1] = 0x91;
    regs_[0][ir::INT_CONFIG1] = 0x10;
    regs_[0][ir::INT_SOURCE0] = 0x10;
    regs_[0][ir::FIFO_CONFIG1] = 0x00;
    bank_ = 0;
    fifo_.clear();
    reset_t_ns_ = clock_.now_ns();
    // The device time stamp restarts from 0 at the reset; sample numbers k go on.
    reanchor();
    ++resets;
  }
  void reanchor() {
    anchor_k_ = next_k_;
    anchor_t_ns_ = clock_.now_ns() + period_ns();
    next_edge_k_ = std::max(next_edge_k_, anchor_k_);
  }
  [[nodiscard]] bool sampling() const {
    return (regs_[0][ir::PWR_MGMT0] & 0x0F) == 0x0F && (regs_[0][ir::FIFO_CONFIG] & 0xC0) != 0 &&
           (regs_[0][ir::FIFO_CONFIG1] & 0x03) == 0x03;
  }
  void generate() {
    const std::int64_t now = clock_.now_ns();
    while (sample_t_ns(next_k_) <= now) {
      const std::int64_t t = sample_t_ns(next_k_);
      if (sampling() && t >= sensors_on_t_ns_) {
        Icm42688RawPacket p = pattern(next_k_, regs_[0][ir::GYRO_CONFIG0] >> 5, regs_[0][ir::ACCEL_CONFIG0] >> 5);
        const double dev_us = static_cast<double>(t - reset_t_ns_) * (1.0 + clock_ppm * 1e-6) / 1000.0;
        p.timestamp_us = static_cast<std::uint16_t>(static_cast<std::int64_t>(dev_us) & 0xFFFF);
        const auto bytes = encode_icm42688_packet(p);
        if (fifo_.size() + bytes.size() <= ir::kFifoBytes) {
          for (const std::uint8_t v : bytes) fifo_.push(v);
        } else {
          regs_[0][ir::INT_STATUS] |= ir::INT_STATUS_FIFO_FULL;  // stop-on-full: new data lost
        }
      }
      ++next_k_;
    }
  }
  std::uint8_t read_reg(std::uint8_t bank, std::uint8_t addr, bool first) {
    if (bank == 0) {
      if (addr == ir::WHO_AM_I) return static_cast<std::uint8_t>(who_am_i);
      if (addr == ir::REG_BANK_SEL) return bank_;
      if (addr == ir::FIFO_COUNTH) {
        latched_count_ = fifo_.size();
        return static_cast<std::uint8_t>(latched_count_ >> 8);
      }
      if (addr == ir::FIFO_COUNTL) return static_cast<std::uint8_t>((first ? fifo_.size() : latched_count_) & 0xFF);
      if (addr == ir::FIFO_DATA) {
        if (fifo_.empty()) return 0xFF;
        const std::uint8_t b = fifo_.front();
        fifo_.pop_front();
        return b;
      }
    }
    return regs_[bank][addr];
  }
  void write_reg(std::uint8_t bank, std::uint8_t addr, std::uint8_t v) {
    if (addr == ir::REG_BANK_SEL) {
      bank_ = v & 0x07;
      return;
    }
    if (bank == 0 && addr == stuck_reg) return;
    if (bank == 0 && addr == ir::DEVICE_CONFIG && (v & ir::DEVICE_CONFIG_SOFT_RESET) != 0) {
      reset_registers();
      return;
    }
    if (bank == 0 && addr == ir::SIGNAL_PATH_RESET) {
      if ((v & ir::SIGNAL_PATH_RESET_FIFO_FLUSH) != 0) fifo_.clear();
      return;
    }
    if (bank == 0 && addr == ir::PWR_MGMT0 && (regs_[0][addr] & 0x0F) != 0x0F && (v & 0x0F) == 0x0F) {
      sensors_on_t_ns_ = clock_.now_ns();
    }
    const bool odr_change = bank == 0 && addr == ir::GYRO_CONFIG0 && ((regs_[0][addr] ^ v) & 0x0F) != 0;
    if (bank < regs_.size()) regs_[bank][addr] = v;
    if (odr_change) reanchor();
  }

  FakeClock& clock_;
  std::array<std::array<std::uint8_t, 128>, 5> regs_{};
  std::uint8_t bank_ = 0;
  // A byte ring (no allocation, so the driver's read path can be checked allocation-free).
  struct ByteRing {
    std::array<std::uint8_t, 2 * ir::kFifoBytes> b{};
    std::size_t head = 0, n = 0;
    [[nodiscard]] std::size_t size() const { return n; }
    [[nodiscard]] bool empty() const { return n == 0; }
    void clear() { head = n = 0; }
    void push(std::uint8_t v) {
      if (n < b.size()) b[(head + n++) % b.size()] = v;
    }
    std::uint8_t front() const { return b[head]; }
    void pop_front() {
      head = (head + 1) % b.size();
      --n;
    }
  } fifo_;
  std::size_t latched_count_ = 0;
  std::int64_t reset_t_ns_ = 0;
  std::int64_t sensors_on_t_ns_ = 0;
  std::uint64_t next_k_ = 0;
  std::uint64_t anchor_k_ = 0;
  std::int64_t anchor_t_ns_ = 0;
  std::uint64_t next_edge_k_ = 0;
};

// The driver owns its SpiDevice; the test keeps the chip.
class FakeSpiLink final : public SpiDevice {
 public:
  explicit FakeSpiLink(FakeIcm42688Chip& chip) : chip_(chip) {}
  hal::IoStatus transfer(std::span<const std::uint8_t> tx, std::span<std::uint8_t> rx) noexcept override {
    return chip_.transfer(tx, rx);
  }
  [[nodiscard]] const std::string& name() const noexcept override { return name_; }

 private:
  FakeIcm42688Chip& chip_;
  std::string name_ = "/dev/spidev-fake";
};

}  // namespace vio::drivers::test
