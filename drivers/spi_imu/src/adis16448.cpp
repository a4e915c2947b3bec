#include "vio/drivers/spi_imu/adis16448.hpp"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>

#include "vio/rt/clock.hpp"

namespace vio::drivers {

namespace ar = adis16448;
using hal::IoStatus;

namespace {

constexpr std::size_t kMaxDrainEdges = 1024;  // the kernel queues 16 per line (gpiolib-cdev.c); fakes more
constexpr int kProdIdAttempts = 3;            // PROD_ID read again 100 ms apart while the reset settles
constexpr std::int64_t kProdIdRetryNs = 100'000'000;
constexpr int kSelfTestPolls = 10;            // MSC_CTRL bit 10 polled 10 ms apart after the 45 ms
constexpr std::int64_t kSelfTestPollNs = 10'000'000;

const char* prod_id_hint(std::uint16_t v) noexcept {
  if (v == 0x0000 || v == 0xFFFF) return "nothing answers: check wiring, chip select, SPI mode 3 and RST";
  return "another chip on this chip select?";
}

}  // namespace

std::int64_t Adis16448::MonotonicClock::now_ns() const { return rt::monotonic_now_ns(); }
void Adis16448::MonotonicClock::sleep_until_ns(std::int64_t t_ns) { (void)rt::sleep_until_ns(t_ns); }

Adis16448::Adis16448(Adis16448Config config, std::unique_ptr<SpiDevice> spi, std::unique_ptr<hal::GpioEdges> data_ready,
                     hal::Clock* clock)
    : config_(std::move(config)),
      spi_(std::move(spi)),
      data_ready_(std::move(data_ready)),
      clock_(clock != nullptr ? *clock : static_cast<hal::Clock&>(monotonic_)),
      table_(adis16448_register_table(config_)),
      period_ns_(adis16448_sample_time_ns(1, config_.decimation_log2)),
      gyro_scale_(adis16448_gyro_rps_per_lsb(config_.gyro_range_dps)),
      accel_scale_(adis16448_accel_mps2_per_lsb()),
      burst_bytes_(adis16448_burst_bytes(config_.burst_crc)),
      model_(config_.clock),
      rest_(config_.rest_check_samples, config_.rest_accel_tol_mps2, config_.rest_gyro_max_rps) {
  if (!spi_) throw std::invalid_argument("Adis16448: no SPI device");
}

Adis16448::~Adis16448() = default;

void Adis16448::set_error(const char* fmt, ...) noexcept {
  const int n = std::snprintf(error_.data(), error_.size(), "ADIS16448 on %s: ", spi_->name().c_str());
  if (n < 0 || static_cast<std::size_t>(n) >= error_.size()) return;
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(error_.data() + n, error_.size() - static_cast<std::size_t>(n), fmt, ap);
  va_end(ap);
}

IoStatus Adis16448::read_regs(std::span<const std::uint8_t> regs, std::span<std::uint16_t> vals) noexcept {
  // Frame j sends the read of regs[j]; its answer comes in frame j + 1, so n + 1 frames (the
  // last one reads FLASH_CNT, harmless).
  const std::size_t n = regs.size();
  if (n == 0 || n + 1 > SpiDevice::kMaxFrames || vals.size() < n) return IoStatus::bad_data;
  for (std::size_t j = 0; j <= n; ++j) {
    tx_[2 * j] = j < n ? static_cast<std::uint8_t>(regs[j] & 0x7E) : ar::FLASH_CNT;
    tx_[2 * j + 1] = 0;
  }
  const std::size_t bytes = 2 * (n + 1);
  const IoStatus st = spi_->transfer_frames(std::span(tx_.data(), bytes), std::span(rx_.data(), bytes), 2, ar::kStallUs);
  if (st != IoStatus::ok) return st;
  for (std::size_t j = 0; j < n; ++j) {
    vals[j] = static_cast<std::uint16_t>((rx_[2 * (j + 1)] << 8) | rx_[2 * (j + 1) + 1]);
  }
  return IoStatus::ok;
}

IoStatus Adis16448::read_reg(std::uint8_t reg, std::uint16_t& val) noexcept {
  std::array<std::uint16_t, 1> v{};
  const std::array<std::uint8_t, 1> r{reg};
  const IoStatus st = read_regs(r, v);
  val = v[0];
  return st;
}

IoStatus Adis16448::write_byte(std::uint8_t addr, std::uint8_t value) noexcept {
  tx_[0] = static_cast<std::uint8_t>(ar::kWriteFlag | (addr & 0x7F));
  tx_[1] = value;
  return spi_->transfer_frames(std::span(tx_.data(), 2), std::span(rx_.data(), 2), 2, ar::kStallUs);
}

IoStatus Adis16448::write_reg(std::uint8_t reg, std::uint16_t value) noexcept {
  // One byte per frame, low (even address) then high (odd address).
  tx_[0] = static_cast<std::uint8_t>(ar::kWriteFlag | (reg & 0x7E));
  tx_[1] = static_cast<std::uint8_t>(value & 0xFF);
  tx_[2] = static_cast<std::uint8_t>(ar::kWriteFlag | ((reg & 0x7E) + 1));
  tx_[3] = static_cast<std::uint8_t>(value >> 8);
  return spi_->transfer_frames(std::span(tx_.data(), 4), std::span(rx_.data(), 4), 2, ar::kStallUs);
}

IoStatus Adis16448::burst() noexcept {
  // 0x3E00, then the output words with chip select held (one transfer).
  btx_.fill(0);
  btx_[0] = static_cast<std::uint8_t>(ar::kBurstCommand >> 8);
  btx_[1] = static_cast<std::uint8_t>(ar::kBurstCommand & 0xFF);
  return spi_->transfer(std::span(btx_.data(), burst_bytes_), std::span(brx_.data(), burst_bytes_));
}

void Adis16448::drain_edges() noexcept {
  have_pending_edge_ = false;
  if (!data_ready_) return;
  hal::GpioEdge e;
  for (std::size_t k = 0; k < kMaxDrainEdges && data_ready_->wait(e, 0) == IoStatus::ok; ++k) {
  }
}

IoStatus Adis16448::self_test() noexcept {
  // MSC_CTRL bit 10 starts the internal self-test; it clears itself when done (> 45 ms), then
  // DIAG_STAT bit 5 and bits 15:10 (per axis), 1:0 (baro, mag) hold the result.
  self_test_result_.store(static_cast<std::uint8_t>(Adis16448SelfTest::not_run), std::memory_order_relaxed);
  IoStatus st = write_byte(ar::MSC_CTRL + 1, static_cast<std::uint8_t>(ar::MSC_CTRL_SELF_TEST >> 8));
  if (st != IoStatus::ok) {
    set_error("self-test start (MSC_CTRL write) failed: %s", hal::to_string(st));
    return st;
  }
  clock_.sleep_until_ns(clock_.now_ns() + ar::kSelfTestNs);
  std::uint16_t msc = ar::MSC_CTRL_SELF_TEST;
  for (int i = 0; i < kSelfTestPolls && (msc & ar::MSC_CTRL_SELF_TEST) != 0; ++i) {
    clock_.sleep_until_ns(clock_.now_ns() + kSelfTestPollNs);
    if ((st = read_reg(ar::MSC_CTRL, msc)) != IoStatus::ok) {
      set_error("self-test (MSC_CTRL read) failed: %s", hal::to_string(st));
      return st;
    }
  }
  if ((msc & ar::MSC_CTRL_SELF_TEST) != 0) {
    set_error("self-test did not finish: MSC_CTRL (0x34) bit 10 still set after %lld ms",
              static_cast<long long>((ar::kSelfTestNs + kSelfTestPolls * kSelfTestPollNs) / 1'000'000));
    return IoStatus::io_error;
  }
  std::uint16_t diag = 0;
  if ((st = read_reg(ar::DIAG_STAT, diag)) != IoStatus::ok) {
    set_error("self-test (DIAG_STAT read) failed: %s", hal::to_string(st));
    return st;
  }
  self_test_diag_.store(diag, std::memory_order_relaxed);
  const auto inertial = static_cast<std::uint16_t>(ar::DIAG_GYRO_SELF_TEST_FAIL | ar::DIAG_ACCEL_SELF_TEST_FAIL);
  if ((diag & ar::DIAG_SELF_TEST_FAIL) != 0 && (diag & inertial) != 0) {
    self_test_result_.store(static_cast<std::uint8_t>(Adis16448SelfTest::failed), std::memory_order_relaxed);
    char axes[64] = "";
    static constexpr const char* kNames[6] = {"gyro X", "gyro Y", "gyro Z", "accel X", "accel Y", "accel Z"};
    for (unsigned b = 0; b < 6; ++b) {
      if ((diag & (1U << (10 + b))) != 0) {
        std::strncat(axes, " ", sizeof axes - std::strlen(axes) - 1);
        std::strncat(axes, kNames[b], sizeof axes - std::strlen(axes) - 1);
      }
    }
    set_error("self-test failed: DIAG_STAT (0x3C) 0x%04X, failing:%s", static_cast<unsigned>(diag), axes);
    return IoStatus::io_error;
  }
  // Magnetometer and barometer failures (bits 0, 1) are tolerated: a strong field nearby fails
  // the magnetometer's test, and neither is used here.
  self_test_result_.store(static_cast<std::uint8_t>(Adis16448SelfTest::passed), std::memory_order_relaxed);
  return IoStatus::ok;
}

IoStatus Adis16448::configure() noexcept {
  error_[0] = '\0';
  resets_.fetch_add(1, std::memory_order_relaxed);
  IoStatus st = write_byte(ar::GLOB_CMD, static_cast<std::uint8_t>(ar::GLOB_CMD_SOFTWARE_RESET));
  if (st != IoStatus::ok) {
    set_error("software reset (GLOB_CMD write) failed: %s", hal::to_string(st));
    return st;
  }
  clock_.sleep_until_ns(clock_.now_ns() + ar::kResetRecoveryNs);
  std::uint16_t prod = 0;
  for (int attempt = 0; attempt < kProdIdAttempts; ++attempt) {
    if (attempt > 0) clock_.sleep_until_ns(clock_.now_ns() + kProdIdRetryNs);
    if ((st = read_reg(ar::PROD_ID, prod)) != IoStatus::ok) {
      set_error("PROD_ID read failed: %s", hal::to_string(st));
      return st;
    }
    if (prod == ar::kProdId) break;
  }
  if (prod != ar::kProdId) {
    set_error("PROD_ID (0x56) read 0x%04X, expected 0x%04X (16448) (%s)", static_cast<unsigned>(prod),
              static_cast<unsigned>(ar::kProdId), prod_id_hint(prod));
    return IoStatus::no_device;
  }
  if (config_.self_test && (st = self_test()) != IoStatus::ok) return st;
  for (const Adis16448Register& r : table_) {
    std::uint16_t v = 0;
    if ((st = read_reg(r.reg, v)) != IoStatus::ok) {
      set_error("reading %s failed: %s", r.name, hal::to_string(st));
      return st;
    }
    if ((st = write_reg(r.reg, apply(r, v))) != IoStatus::ok) {
      set_error("writing %s failed: %s", r.name, hal::to_string(st));
      return st;
    }
  }
  for (const Adis16448Register& r : table_) {
    std::uint16_t v = 0;
    if ((st = read_reg(r.reg, v)) != IoStatus::ok) {
      set_error("reading back %s failed: %s", r.name, hal::to_string(st));
      return st;
    }
    if (!matches(r, v)) {
      const bool crc_missing = r.reg == ar::MSC_CTRL && config_.burst_crc && (v & ar::MSC_CTRL_BURST_CRC) == 0 &&
                               matches(Adis16448Register{r.reg, static_cast<std::uint16_t>(r.set & ~ar::MSC_CTRL_BURST_CRC),
                                                         r.clear, r.name},
                                       v);
      set_error("configuration did not stick: %s%s", describe_mismatch(r, v).c_str(),
                crc_missing ? " (no burst CRC: an ADIS16448AMLZ? set burst_crc false)" : "");
      return IoStatus::io_error;
    }
  }
  new_baseline();
  consecutive_errors_ = 0;
  return IoStatus::ok;
}

void Adis16448::new_baseline() noexcept {
  // The sample grid is unknown after a reset or rewrite: a new numbering and a new clock model;
  // seq continues (how many samples were lost across it is unknown).
  have_ref_ = false;
  have_prev_frame_ = false;
  model_.reset();
  drain_edges();  // edges from before (another rate, or before the reset) must not be paired
}

IoStatus Adis16448::start() {
  stop();
  next_seq_ = 0;
  have_t_ = false;
  rest_.restart();
  need_reinit_ = false;
  check_now_ = false;
  reads_since_check_ = 0;
  check_index_ = 0;
  const IoStatus st = configure();
  running_ = st == IoStatus::ok;
  return st;
}

void Adis16448::stop() {
  if (!running_) return;
  running_ = false;
  // Data ready off (MSC_CTRL bit 2 clear), so DIO1 stops pulsing; best effort. The chip keeps
  // sampling (it has no sleep mode in this driver's use).
  const Adis16448Register& msc = table_.back();
  (void)write_reg(ar::MSC_CTRL, static_cast<std::uint16_t>(msc.set & ~ar::MSC_CTRL_DR_ENABLE));
}

IoStatus Adis16448::fail(IoStatus st) noexcept {
  read_errors_.fetch_add(1, std::memory_order_relaxed);
  if (++consecutive_errors_ >= config_.max_consecutive_errors && !need_reinit_) {
    need_reinit_ = true;
    next_reinit_ns_ = clock_.now_ns();
  }
  return st;
}

IoStatus Adis16448::check_next_register() noexcept {
  const Adis16448Register& r = table_[check_index_];
  check_index_ = (check_index_ + 1) % table_.size();
  config_checks_.fetch_add(1, std::memory_order_relaxed);
  std::uint16_t v = 0;
  if (const IoStatus st = read_reg(r.reg, v); st != IoStatus::ok) return st;
  if (matches(r, v)) return IoStatus::ok;
  // Changed behind our back (a brown-out reset the chip, a glitch): rewrite every wrong register
  // and start a new baseline (the rate may have changed, and the sample grid restarted).
  reinits_.fetch_add(1, std::memory_order_relaxed);
  for (const Adis16448Register& q : table_) {
    if (const IoStatus st = read_reg(q.reg, v); st != IoStatus::ok) return st;
    if (!matches(q, v)) {
      config_rewrites_.fetch_add(1, std::memory_order_relaxed);
      if (const IoStatus st = write_reg(q.reg, apply(q, v)); st != IoStatus::ok) return st;
    }
  }
  new_baseline();
  return IoStatus::ok;
}

bool Adis16448::take_frame(hal::ImuSample& s, std::int64_t t_ref_ns) noexcept {
  // Number the sample on the chip's grid: the reference-time gap in (drift-corrected) periods.
  std::int64_t k = 0;
  if (have_ref_) {
    const double period = static_cast<double>(period_ns_) * (1.0 + (model_.has_drift() ? model_.drift_ppm() * 1e-6 : 0.0));
    const auto steps = static_cast<std::int64_t>(std::llround(static_cast<double>(t_ref_ns - last_ref_ns_) / period));
    if (steps < 1) {
      // Closer than half a period to the previous one: not a new sample slot.
      rejected_.fetch_add(1, std::memory_order_relaxed);
      non_increasing_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    if (steps > 1) dropped_.fetch_add(static_cast<std::uint64_t>(steps - 1), std::memory_order_relaxed);
    k = k_ + steps;
  } else {
    seq_base_ = next_seq_;
  }

  Adis16448RawFrame f;
  const Adis16448Frame kind = decode_adis16448_burst(std::span<const std::uint8_t>(brx_.data(), burst_bytes_),
                                                     config_.burst_crc, f);
  if (kind != Adis16448Frame::ok) {
    rejected_.fetch_add(1, std::memory_order_relaxed);
    switch (kind) {
      case Adis16448Frame::bad_crc: bad_crc_.fetch_add(1, std::memory_order_relaxed); break;
      case Adis16448Frame::all_zeros: all_zero_.fetch_add(1, std::memory_order_relaxed); break;
      case Adis16448Frame::all_ones: all_one_.fetch_add(1, std::memory_order_relaxed); break;
      case Adis16448Frame::spi_error: spi_error_frames_.fetch_add(1, std::memory_order_relaxed); break;
      default: break;
    }
    check_now_ = true;  // a reset chip (CRC off, data ready off) shows first as bad frames
    if (!data_ready_) return false;  // polling: no slot identity without a good frame
    // With data ready the slot is known: it is used (its seq is skipped), not counted as lost.
    have_ref_ = true;
    last_ref_ns_ = t_ref_ns;
    k_ = k;
    next_seq_ = seq_base_ + static_cast<std::uint64_t>(k) + 1;
    return false;
  }
  if ((f.diag_stat & ar::DIAG_OVERRANGE) != 0) diag_overrange_.fetch_add(1, std::memory_order_relaxed);
  last_frame_ = f;
  have_ref_ = true;
  last_ref_ns_ = t_ref_ns;
  k_ = k;
  const std::uint64_t seq = seq_base_ + static_cast<std::uint64_t>(k);
  next_seq_ = seq + 1;

  const std::int64_t d_ns = adis16448_sample_time_ns(k, config_.decimation_log2);
  clock_observations_.fetch_add(1, std::memory_order_relaxed);
  if (!model_.observe(d_ns, t_ref_ns)) clock_resets_.fetch_add(1, std::memory_order_relaxed);
  drift_valid_.store(model_.has_drift(), std::memory_order_relaxed);
  drift_ppm_.store(model_.drift_ppm(), std::memory_order_relaxed);

  s.t_ns = model_.to_host_ns(d_ns) - config_.fixed_latency_ns;
  s.seq = seq;
  const auto& R = config_.R_i_s;
  for (std::size_t r = 0; r < 3; ++r) {
    double g = 0.0, a = 0.0;
    for (std::size_t c = 0; c < 3; ++c) {
      g += R[3 * r + c] * static_cast<double>(f.gyro[c]);
      a += R[3 * r + c] * static_cast<double>(f.accel[c]);
    }
    s.gyro_rps[r] = g * gyro_scale_;
    s.accel_mps2[r] = a * accel_scale_;
  }
  s.temperature_c = static_cast<float>(adis16448_temperature_c(f.temp));
  if (have_t_ && s.t_ns <= last_t_ns_) {
    rejected_.fetch_add(1, std::memory_order_relaxed);
    non_increasing_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  have_t_ = true;
  last_t_ns_ = s.t_ns;
  rest_.add(s);
  const RestCheckReport& rep = rest_.report();
  rest_result_.store(static_cast<std::uint8_t>(rep.result), std::memory_order_relaxed);
  rest_accel_.store(rep.accel_norm_mps2, std::memory_order_relaxed);
  rest_gyro_.store(rep.gyro_norm_rps, std::memory_order_relaxed);
  rest_samples_.store(rep.samples, std::memory_order_relaxed);
  return true;
}

IoStatus Adis16448::read(std::span<hal::ImuSample> out, std::size_t& n_out, std::int64_t timeout_ns) {
  n_out = 0;
  if (!running_) return IoStatus::not_started;
  if (out.empty()) return IoStatus::bad_data;
  const std::int64_t deadline_ns = clock_.now_ns() + std::max<std::int64_t>(timeout_ns, 0);

  if (need_reinit_) {
    if (clock_.now_ns() < next_reinit_ns_) {
      clock_.sleep_until_ns(std::min(next_reinit_ns_, deadline_ns));
      if (clock_.now_ns() < next_reinit_ns_) return IoStatus::timeout;
    }
    reinits_.fetch_add(1, std::memory_order_relaxed);
    const IoStatus st = configure();
    if (st != IoStatus::ok) {
      read_errors_.fetch_add(1, std::memory_order_relaxed);
      next_reinit_ns_ = clock_.now_ns() + config_.reinit_backoff_ns;
      return st;
    }
    need_reinit_ = false;
  }

  // The re-check runs on every call, data or not (a chip that reset itself may have its data
  // ready off), and at once after a bad frame.
  if (++reads_since_check_ >= config_.recheck_every_reads || check_now_) {
    reads_since_check_ = 0;
    check_now_ = false;
    if (const IoStatus st = check_next_register(); st != IoStatus::ok) return fail(st);
  }

  // One sample per call: the chip holds only its newest one.
  for (;;) {
    std::int64_t t_ref_ns = 0;
    std::size_t edges = 0;
    if (data_ready_) {
      hal::GpioEdge e;
      if (have_pending_edge_) {
        e = pending_edge_;
        have_pending_edge_ = false;
      } else {
        const IoStatus st = data_ready_->wait(e, std::max<std::int64_t>(deadline_ns - clock_.now_ns(), 0));
        if (st == IoStatus::timeout) return IoStatus::timeout;
        if (st != IoStatus::ok) {
          read_errors_.fetch_add(1, std::memory_order_relaxed);
          return st;
        }
      }
      edges = 1;
      t_ref_ns = e.t_ns;
      // Queued edges: the reader came late and the registers hold the newest sample.
      while (edges < kMaxDrainEdges && data_ready_->wait(e, 0) == IoStatus::ok) {
        ++edges;
        t_ref_ns = e.t_ns;
      }
    } else if (have_prev_frame_) {
      // Polling: every 1/6..1/3 of a period, so that the interval between two reads that see a
      // new sample is within (2/3, 4/3) periods and rounds to one step (at half a period it can
      // be 1.5 and the step count is ambiguous). The interval is dithered (golden-ratio
      // sequence): at a fixed interval the reads lock to a fixed phase after the chip's updates,
      // and the clock model's lower envelope would never see a read right after one.
      const std::int64_t next_ns = std::max(clock_.now_ns(), next_poll_ns_);
      if (next_ns > deadline_ns) {
        clock_.sleep_until_ns(deadline_ns);
        empty_waits_.fetch_add(1, std::memory_order_relaxed);
        return IoStatus::timeout;
      }
      clock_.sleep_until_ns(next_ns);
    }
    const std::int64_t t_before_ns = clock_.now_ns();
    if (const IoStatus st = burst(); st != IoStatus::ok) return fail(st);
    consecutive_errors_ = 0;
    if (data_ready_) {
      // An edge stamped before the burst began: the registers had already moved on to that
      // sample, which is the one just read. One stamped later is the next read's.
      hal::GpioEdge e;
      while (edges < kMaxDrainEdges && data_ready_->wait(e, 0) == IoStatus::ok) {
        if (e.t_ns > t_before_ns) {
          pending_edge_ = e;
          have_pending_edge_ = true;
          break;
        }
        ++edges;
        t_ref_ns = e.t_ns;
      }
      edges_.fetch_add(edges, std::memory_order_relaxed);
      if (edges > 1) overruns_.fetch_add(1, std::memory_order_relaxed);
    } else {
      t_ref_ns = t_before_ns;
      poll_dither_ += 0.6180339887498949;
      if (poll_dither_ >= 1.0) poll_dither_ -= 1.0;
      next_poll_ns_ = t_before_ns + period_ns_ / 6 +
                      static_cast<std::int64_t>(static_cast<double>(period_ns_ / 6) * poll_dither_);
      // The same sample as the previous read (nothing new since): not a sample.
      const bool same = have_prev_frame_ && std::memcmp(prev_frame_.data() + 2, brx_.data() + 2, burst_bytes_ - 2) == 0;
      std::memcpy(prev_frame_.data(), brx_.data(), burst_bytes_);
      have_prev_frame_ = true;
      if (same) {
        duplicates_.fetch_add(1, std::memory_order_relaxed);
        if (clock_.now_ns() >= deadline_ns) return IoStatus::timeout;
        continue;
      }
    }
    if (take_frame(out[0], t_ref_ns)) {
      n_out = 1;
      samples_.fetch_add(1, std::memory_order_relaxed);
      return IoStatus::ok;
    }
    if (clock_.now_ns() >= deadline_ns) return IoStatus::timeout;
  }
}

hal::ImuStats Adis16448::stats() const { return detailed_stats().hal; }

Adis16448Stats Adis16448::detailed_stats() const {
  Adis16448Stats s;
  const auto r = std::memory_order_relaxed;
  s.hal.samples = samples_.load(r);
  s.hal.dropped = dropped_.load(r);
  s.hal.read_errors = read_errors_.load(r);
  s.hal.rejected = rejected_.load(r);
  s.overruns = overruns_.load(r);
  s.bad_crc = bad_crc_.load(r);
  s.all_zero_frames = all_zero_.load(r);
  s.all_one_frames = all_one_.load(r);
  s.spi_error_frames = spi_error_frames_.load(r);
  s.diag_overrange = diag_overrange_.load(r);
  s.duplicates = duplicates_.load(r);
  s.non_increasing = non_increasing_.load(r);
  s.empty_waits = empty_waits_.load(r);
  s.config_checks = config_checks_.load(r);
  s.config_rewrites = config_rewrites_.load(r);
  s.resets = resets_.load(r);
  s.reinits = reinits_.load(r);
  s.edges = edges_.load(r);
  s.clock_observations = clock_observations_.load(r);
  s.clock_resets = clock_resets_.load(r);
  s.drift_valid = drift_valid_.load(r);
  s.drift_ppm = drift_ppm_.load(r);
  s.self_test = static_cast<Adis16448SelfTest>(self_test_result_.load(r));
  s.self_test_diag = self_test_diag_.load(r);
  s.rest.result = static_cast<RestCheckResult>(rest_result_.load(r));
  s.rest.accel_norm_mps2 = rest_accel_.load(r);
  s.rest.gyro_norm_rps = rest_gyro_.load(r);
  s.rest.samples = rest_samples_.load(r);
  return s;
}

std::unique_ptr<Adis16448> open_adis16448(const Adis16448DeviceConfig& config) {
  validate(config.imu);
  if (config.spi.mode != 3) {
    throw std::invalid_argument("Adis16448DeviceConfig.spi.mode: " + std::to_string(config.spi.mode) +
                                " is not 3 (the ADIS16448 samples on the rising edge with SCLK idle high)");
  }
  if (config.spi.speed_hz == 0 || config.spi.speed_hz > ar::kMaxBurstSclkHz) {
    throw std::invalid_argument("Adis16448DeviceConfig.spi.speed_hz: " + std::to_string(config.spi.speed_hz) +
                                " is not in 1..1000000 (burst reads allow at most 1 MHz)");
  }
  if (config.spi.bits_per_word != 8) {
    throw std::invalid_argument("Adis16448DeviceConfig.spi.bits_per_word: " +
                                std::to_string(config.spi.bits_per_word) + " is not 8 (16-bit frames are sent MSB first as two bytes)");
  }
  auto spi = std::make_unique<SpidevDevice>(config.spi);
  std::unique_ptr<hal::GpioEdges> edges;
  if (config.data_ready) {
    GpiodEdgesConfig g = *config.data_ready;
    g.edges = GpioEdgeKind::rising;  // DIO1 active high (MSC_CTRL bit 1): one rising edge per sample
    edges = std::make_unique<GpiodEdges>(std::move(g));
  }
  return std::make_unique<Adis16448>(config.imu, std::move(spi), std::move(edges));
}

}  // namespace vio::drivers
