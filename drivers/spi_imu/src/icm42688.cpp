#include "vio/drivers/spi_imu/icm42688.hpp"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <stdexcept>

#include "vio/drivers/spi_imu/icm42688_fifo.hpp"
#include "vio/rt/clock.hpp"

namespace vio::drivers {

namespace ir = icm42688;
using hal::IoStatus;

namespace {

constexpr std::int64_t kResetWaitNs = 2'000'000;    // DS-000347 14.2: 1 ms after SOFT_RESET_CONFIG
constexpr std::int64_t kPowerOnWaitNs = 1'000'000;  // 14.29: no register write for 200 us after PWR_MGMT0
constexpr std::size_t kMaxDrainEdges = 1024;  // the kernel queues 16 per line (gpiolib-cdev.c); fakes more

std::int64_t period_us_of(std::uint32_t odr_hz) { return 1'000'000 / static_cast<std::int64_t>(odr_hz); }

const char* who_am_i_hint(std::uint8_t v) noexcept {
  if (v == 0x00 || v == 0xFF) return "nothing answers: check wiring, chip select and SPI mode";
  return "another chip on this chip select?";
}

}  // namespace

std::int64_t Icm42688::MonotonicClock::now_ns() const { return rt::monotonic_now_ns(); }
void Icm42688::MonotonicClock::sleep_until_ns(std::int64_t t_ns) { (void)rt::sleep_until_ns(t_ns); }

Icm42688::Icm42688(Icm42688Config config, std::unique_ptr<SpiDevice> spi, std::unique_ptr<hal::GpioEdges> data_ready,
                   hal::Clock* clock)
    : config_(std::move(config)),
      spi_(std::move(spi)),
      data_ready_(std::move(data_ready)),
      clock_(clock != nullptr ? *clock : static_cast<hal::Clock&>(monotonic_)),
      table_(icm42688_register_table(config_, data_ready_ != nullptr)),
      period_us_(period_us_of(config_.odr_hz)),
      gyro_scale_(icm42688_gyro_rps_per_lsb(config_.gyro_fs_dps)),
      accel_scale_(icm42688_accel_mps2_per_lsb(config_.accel_fs_g)),
      model_(config_.clock),
      rest_(config_.rest_check_samples, config_.rest_accel_tol_mps2, config_.rest_gyro_max_rps) {
  if (!spi_) throw std::invalid_argument("Icm42688: no SPI device");
}

Icm42688::~Icm42688() = default;

void Icm42688::set_error(const char* fmt, ...) noexcept {
  const int n = std::snprintf(error_.data(), error_.size(), "ICM-42688 on %s: ", spi_->name().c_str());
  if (n < 0 || static_cast<std::size_t>(n) >= error_.size()) return;
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(error_.data() + n, error_.size() - static_cast<std::size_t>(n), fmt, ap);
  va_end(ap);
}

IoStatus Icm42688::select_bank(std::uint8_t bank) noexcept {
  if (bank_ == bank) return IoStatus::ok;
  tx_[0] = ir::REG_BANK_SEL;
  tx_[1] = bank;
  const IoStatus st = spi_->transfer(std::span(tx_.data(), 2), std::span(rx_.data(), 2));
  bank_ = st == IoStatus::ok ? bank : -1;
  return st;
}

IoStatus Icm42688::read_regs(std::uint8_t bank, std::uint8_t reg, std::size_t n) noexcept {
  if (const IoStatus st = select_bank(bank); st != IoStatus::ok) return st;
  tx_[0] = static_cast<std::uint8_t>(reg | ir::kReadFlag);
  std::fill_n(tx_.begin() + 1, n, std::uint8_t{0});
  return spi_->transfer(std::span(tx_.data(), n + 1), std::span(rx_.data(), n + 1));
}

IoStatus Icm42688::write_reg(std::uint8_t bank, std::uint8_t reg, std::uint8_t value) noexcept {
  if (const IoStatus st = select_bank(bank); st != IoStatus::ok) return st;
  tx_[0] = reg;
  tx_[1] = value;
  return spi_->transfer(std::span(tx_.data(), 2), std::span(rx_.data(), 2));
}

IoStatus Icm42688::read_fifo_count(std::size_t& bytes) noexcept {
  const IoStatus st = read_regs(0, ir::FIFO_COUNTH, 2);
  bytes = st == IoStatus::ok ? static_cast<std::size_t>((rx_[1] << 8) | rx_[2]) : 0;
  return st;
}

IoStatus Icm42688::flush_fifo() noexcept {
  fifo_flushes_.fetch_add(1, std::memory_order_relaxed);
  resync_ = true;
  unpaired_ = 0;
  const IoStatus st = write_reg(0, ir::SIGNAL_PATH_RESET, ir::SIGNAL_PATH_RESET_FIFO_FLUSH);
  drain_edges();  // edges of flushed packets must not be paired with later ones
  return st;
}

void Icm42688::drain_edges() noexcept {
  if (!data_ready_) return;
  hal::GpioEdge e;
  for (std::size_t k = 0; k < kMaxDrainEdges && data_ready_->wait(e, 0) == IoStatus::ok; ++k) {
  }
}

IoStatus Icm42688::configure() noexcept {
  error_[0] = '\0';
  resets_.fetch_add(1, std::memory_order_relaxed);
  bank_ = -1;
  IoStatus st = write_reg(0, ir::DEVICE_CONFIG, ir::DEVICE_CONFIG_SOFT_RESET);
  if (st != IoStatus::ok) {
    set_error("soft reset (DEVICE_CONFIG write) failed: %s", hal::to_string(st));
    return st;
  }
  bank_ = 0;  // the reset selects bank 0
  clock_.sleep_until_ns(clock_.now_ns() + kResetWaitNs);
  if ((st = read_regs(0, ir::WHO_AM_I, 1)) != IoStatus::ok) {
    set_error("WHO_AM_I read failed: %s", hal::to_string(st));
    return st;
  }
  if (const std::uint8_t who = rx_[1]; who != ir::kWhoAmIValue) {
    set_error("WHO_AM_I (0x75) read 0x%02X, expected 0x%02X (%s)", static_cast<unsigned>(who),
              static_cast<unsigned>(ir::kWhoAmIValue), who_am_i_hint(who));
    return IoStatus::no_device;
  }
  for (const Icm42688Register& r : table_) {
    if ((st = read_regs(r.bank, r.reg, 1)) != IoStatus::ok) {
      set_error("reading %s failed: %s", r.name, hal::to_string(st));
      return st;
    }
    if ((st = write_reg(r.bank, r.reg, apply(r, rx_[1]))) != IoStatus::ok) {
      set_error("writing %s failed: %s", r.name, hal::to_string(st));
      return st;
    }
    if (r.reg == ir::PWR_MGMT0) clock_.sleep_until_ns(clock_.now_ns() + kPowerOnWaitNs);
  }
  for (const Icm42688Register& r : table_) {
    if ((st = read_regs(r.bank, r.reg, 1)) != IoStatus::ok) {
      set_error("reading back %s failed: %s", r.name, hal::to_string(st));
      return st;
    }
    if (!matches(r, rx_[1])) {
      set_error("configuration did not stick: %s", describe_mismatch(r, rx_[1]).c_str());
      return IoStatus::io_error;
    }
  }
  if ((st = flush_fifo()) != IoStatus::ok) {
    set_error("FIFO flush failed: %s", hal::to_string(st));
    return st;
  }
  new_baseline();
  consecutive_errors_ = 0;
  return IoStatus::ok;
}

void Icm42688::new_baseline() noexcept {
  // The chip's time-stamp counter restarted (reset) or is unknown: a new unwrap anchor and a new
  // clock model; seq continues (how many samples were lost across it is unknown).
  have_anchor_ = false;
  resync_ = false;
  unpaired_ = 0;
  recent_count_ = 0;
  model_.reset();
}

IoStatus Icm42688::start() {
  stop();
  next_seq_ = 0;
  have_t_ = false;
  rest_.restart();
  need_reinit_ = false;
  reads_since_check_ = 0;
  check_index_ = 0;
  const IoStatus st = configure();
  running_ = st == IoStatus::ok;
  return st;
}

void Icm42688::stop() {
  if (!running_) return;
  running_ = false;
  // Sensors off, so the chip does not keep filling its FIFO; best effort.
  (void)write_reg(0, ir::PWR_MGMT0, 0x00);
}

IoStatus Icm42688::fail(IoStatus st) noexcept {
  read_errors_.fetch_add(1, std::memory_order_relaxed);
  resync_ = true;  // a failed FIFO read may have consumed packets
  if (++consecutive_errors_ >= config_.max_consecutive_errors && !need_reinit_) {
    need_reinit_ = true;
    next_reinit_ns_ = clock_.now_ns();
  }
  return st;
}

IoStatus Icm42688::check_next_register() noexcept {
  const Icm42688Register& r = table_[check_index_];
  check_index_ = (check_index_ + 1) % table_.size();
  config_checks_.fetch_add(1, std::memory_order_relaxed);
  if (const IoStatus st = read_regs(r.bank, r.reg, 1); st != IoStatus::ok) return st;
  if (matches(r, rx_[1])) return IoStatus::ok;
  // Changed behind our back (the chip reset itself, a glitch on the bus): rewrite every register
  // that is wrong, flush the FIFO and start a new time baseline, since a reset also restarted
  // the time-stamp counter.
  reinits_.fetch_add(1, std::memory_order_relaxed);
  for (const Icm42688Register& q : table_) {
    if (const IoStatus st = read_regs(q.bank, q.reg, 1); st != IoStatus::ok) return st;
    if (!matches(q, rx_[1])) {
      config_rewrites_.fetch_add(1, std::memory_order_relaxed);
      if (const IoStatus st = write_reg(q.bank, q.reg, apply(q, rx_[1])); st != IoStatus::ok) return st;
      if (q.reg == ir::PWR_MGMT0) clock_.sleep_until_ns(clock_.now_ns() + kPowerOnWaitNs);
    }
  }
  const IoStatus st = flush_fifo();
  new_baseline();
  return st;
}

std::size_t Icm42688::decode_burst(std::span<hal::ImuSample> out, std::size_t n_packets, bool fresh,
                                   std::int64_t t_host_ns, std::size_t edges, std::int64_t t_edge_ns) noexcept {
  std::size_t m = 0;
  std::size_t processed = 0;
  std::int64_t newest_d_us = 0;
  for (std::size_t k = 0; k < n_packets; ++k) {
    Icm42688RawPacket p;
    const auto bytes = std::span<const std::uint8_t>(rx_.data() + 1 + k * ir::kPacket3Bytes, ir::kPacket3Bytes);
    const Icm42688Packet kind = decode_icm42688_packet(bytes, p);
    if (kind == Icm42688Packet::empty) break;  // fewer packets than counted
    if (kind != Icm42688Packet::ok && kind != Icm42688Packet::invalid_data) {
      // Not packet 3: a misaligned read or a changed configuration. The rest of the FIFO cannot
      // be trusted: flush it and resynchronise on the next packet.
      bad_headers_.fetch_add(1, std::memory_order_relaxed);
      rejected_.fetch_add(1, std::memory_order_relaxed);
      (void)flush_fifo();
      break;
    }
    std::int64_t d_us = 0;
    std::uint64_t seq = next_seq_;
    if (!have_anchor_) {
      d_us = p.timestamp_us;
      have_anchor_ = true;
    } else {
      std::int64_t hint = last_d_us_ + period_us_;
      if (resync_ && model_.valid()) {
        // After a flush: predict this packet's device time from the host clock. The packets of
        // this burst are contiguous and the newest is at most a period old at t_host_ns.
        const std::int64_t last_host_ns = model_.to_host_ns(last_d_us_ * 1000);
        const std::int64_t newest_us = last_d_us_ + (t_host_ns - last_host_ns) / 1000;
        hint = std::max(hint, newest_us - static_cast<std::int64_t>(n_packets - 1 - k) * period_us_);
      }
      d_us = unwrap_icm42688_stamp(p.timestamp_us, hint, last_d_us_);
      const std::int64_t steps = (d_us - last_d_us_ + period_us_ / 2) / period_us_;
      if (steps < 1) {  // closer than half a period to the previous packet: not a new sample
        rejected_.fetch_add(1, std::memory_order_relaxed);
        non_increasing_.fetch_add(1, std::memory_order_relaxed);
        continue;
      }
      if (steps > 1) dropped_.fetch_add(static_cast<std::uint64_t>(steps - 1), std::memory_order_relaxed);
      seq = next_seq_ - 1 + static_cast<std::uint64_t>(steps);
    }
    resync_ = false;
    last_d_us_ = d_us;
    newest_d_us = d_us;
    next_seq_ = seq + 1;
    ++processed;
    recent_d_us_[recent_head_] = d_us;
    recent_head_ = (recent_head_ + 1) % kRecent;
    recent_count_ = std::min(recent_count_ + 1, kRecent);
    if (kind == Icm42688Packet::invalid_data) {
      invalid_samples_.fetch_add(1, std::memory_order_relaxed);
      rejected_.fetch_add(1, std::memory_order_relaxed);
      continue;
    }
    if (m == out.size()) continue;  // cannot happen: n_packets <= out.size()
    hal::ImuSample& s = out[m++];
    s.t_ns = d_us * 1000;  // device time until stamped below
    s.seq = seq;
    const auto& R = config_.R_i_s;
    for (std::size_t r = 0; r < 3; ++r) {
      double g = 0.0, a = 0.0;
      for (std::size_t c = 0; c < 3; ++c) {
        g += R[3 * r + c] * static_cast<double>(p.gyro[c]);
        a += R[3 * r + c] * static_cast<double>(p.accel[c]);
      }
      s.gyro_rps[r] = g * gyro_scale_;
      s.accel_mps2[r] = a * accel_scale_;
    }
    s.temperature_c = static_cast<float>(static_cast<double>(p.temperature) / ir::kFifoTempLsbPerDegC + ir::kTempOffsetDegC);
  }

  // Clock observation: (device time, host time) with the host time never before the sample.
  if (processed > 0) {
    bool have_obs = false;
    std::int64_t obs_d_us = 0, obs_host_ns = 0;
    if (!data_ready_) {
      // Only when the burst emptied the FIFO, so its newest packet is the chip's newest: after a
      // stall (a full FIFO) or with a span too small for the backlog it is older by an unknown
      // amount, and a window made only of such pairs would lift the end of the lower envelope.
      have_obs = fresh;
      obs_d_us = newest_d_us;
      obs_host_ns = t_host_ns;
    } else if (edges > 0) {
      // Edge j since the last pairing announced packet j: the last edge belongs to the packet
      // `age` places before the newest. More packets than edges: their edges are still queued.
      const std::size_t avail = unpaired_ + processed;
      if (edges <= avail) {
        std::size_t age = avail - edges;
        // Edges merge when the interrupt thread runs later than a period (gpiolib-cdev keeps the
        // newest edge's stamp): counted, the edge then pairs with a packet older than the one it
        // announced, and every later pair stays that many periods late until the lower envelope,
        // its good windows aged out, follows them (seen in the qemu guest: stamps 15-30 ms ahead
        // of the read, the model restarting). An edge is not earlier than its packet, so the
        // newer packets whose predicted instant lies a quarter period or more before the edge
        // are candidates: take the newest (never older than the count says). The margin keeps
        // the correction from feeding on itself: with none, a model slightly early moved pairs
        // to newer packets, whose early observations made it earlier still (-7000 ppm in the
        // guest); with it, a lag of at most one period can remain when the edge latency is
        // under a quarter period.
        if (model_.valid()) {
          const std::int64_t margin_ns = period_us_ * 250;
          while (age > 0 && age <= recent_count_ &&
                 model_.to_host_ns(recent_d_us_[(recent_head_ + kRecent - age) % kRecent] * 1000) + margin_ns <= t_edge_ns) {
            --age;
          }
        }
        if (age < recent_count_) {
          have_obs = true;
          obs_d_us = recent_d_us_[(recent_head_ + kRecent - 1 - age) % kRecent];
          obs_host_ns = t_edge_ns;
        }
        unpaired_ = age < kRecent / 2 ? age : 0;  // many unpaired: edges were lost; start over
      } else {
        unpaired_ = 0;  // edges without packets (flushed or lost packets)
      }
    } else {
      unpaired_ += processed;
      if (unpaired_ >= kRecent / 2) unpaired_ = 0;
    }
    if (!have_obs && !model_.valid()) {
      // No edge to pair yet (a new baseline with stale edges): anchor on the read time, as when
      // polling, rather than hold the samples back; later edge pairs pull the line down.
      have_obs = true;
      obs_d_us = newest_d_us;
      obs_host_ns = t_host_ns;
    }
    if (have_obs) {
      clock_observations_.fetch_add(1, std::memory_order_relaxed);
      if (!model_.observe(obs_d_us * 1000, obs_host_ns)) clock_resets_.fetch_add(1, std::memory_order_relaxed);
      drift_valid_.store(model_.has_drift(), std::memory_order_relaxed);
      drift_ppm_.store(model_.drift_ppm(), std::memory_order_relaxed);
    }
  }
  if (!model_.valid()) return 0;  // nothing decoded yet, so nothing to stamp

  std::size_t kept = 0;
  for (std::size_t k = 0; k < m; ++k) {
    hal::ImuSample s = out[k];
    s.t_ns = model_.to_host_ns(s.t_ns) - config_.fixed_latency_ns;
    if (have_t_ && s.t_ns <= last_t_ns_) {
      rejected_.fetch_add(1, std::memory_order_relaxed);
      non_increasing_.fetch_add(1, std::memory_order_relaxed);
      continue;
    }
    have_t_ = true;
    last_t_ns_ = s.t_ns;
    rest_.add(s);
    out[kept++] = s;
  }
  const RestCheckReport& rep = rest_.report();
  rest_result_.store(static_cast<std::uint8_t>(rep.result), std::memory_order_relaxed);
  rest_accel_.store(rep.accel_norm_mps2, std::memory_order_relaxed);
  rest_gyro_.store(rep.gyro_norm_rps, std::memory_order_relaxed);
  rest_samples_.store(rep.samples, std::memory_order_relaxed);
  return kept;
}

IoStatus Icm42688::read(std::span<hal::ImuSample> out, std::size_t& n_out, std::int64_t timeout_ns) {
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

  // The re-check runs on every call, data or not: a chip that reset itself has its sensors and
  // its data-ready interrupt off, and would otherwise never be noticed.
  if (++reads_since_check_ >= config_.recheck_every_reads) {
    reads_since_check_ = 0;
    if (const IoStatus st = check_next_register(); st != IoStatus::ok) return fail(st);
  }

  std::size_t count = 0;
  std::size_t edges = 0;
  std::int64_t t_edge_ns = 0;
  std::int64_t t_host_ns = 0;
  std::int64_t count_transfer_ns = 0;
  for (;;) {
    if (data_ready_) {
      hal::GpioEdge e;
      const std::int64_t left = deadline_ns - clock_.now_ns();
      const IoStatus st = data_ready_->wait(e, std::max<std::int64_t>(left, 0));
      if (st == IoStatus::timeout) return IoStatus::timeout;
      if (st != IoStatus::ok) {
        read_errors_.fetch_add(1, std::memory_order_relaxed);
        return st;
      }
      ++edges;
      t_edge_ns = e.t_ns;
      while (edges < kMaxDrainEdges && data_ready_->wait(e, 0) == IoStatus::ok) {
        ++edges;
        t_edge_ns = e.t_ns;
      }
    }
    const std::int64_t t_before_ns = clock_.now_ns();
    if (const IoStatus st = read_fifo_count(count); st != IoStatus::ok) return fail(st);
    t_host_ns = clock_.now_ns();  // after FIFO_COUNT: every counted packet is older
    count_transfer_ns = t_host_ns - t_before_ns;
    if (count >= ir::kPacket3Bytes) break;
    empty_reads_.fetch_add(1, std::memory_order_relaxed);
    if (t_host_ns >= deadline_ns) return IoStatus::timeout;
    if (!data_ready_) clock_.sleep_until_ns(std::min(deadline_ns, t_host_ns + period_us_ * 500));
  }
  edges_.fetch_add(edges, std::memory_order_relaxed);

  const bool full = count + ir::kPacket3Bytes > ir::kFifoBytes;
  const std::size_t n_packets = std::min({count / ir::kPacket3Bytes, out.size(), ir::kFifoPackets});
  if (const IoStatus st = read_regs(0, ir::FIFO_DATA, n_packets * ir::kPacket3Bytes); st != IoStatus::ok) {
    return fail(st);
  }
  consecutive_errors_ = 0;
  bool fresh = !full && n_packets == count / ir::kPacket3Bytes;
  if (fresh && count_transfer_ns > config_.max_count_transfer_ns) {
    fresh = false;
    slow_count_reads_.fetch_add(1, std::memory_order_relaxed);
  }
  n_out = decode_burst(out, n_packets, fresh, t_host_ns, edges, t_edge_ns);
  if (full) {
    // Stop-on-full: the chip stopped storing when the FIFO filled, so samples were lost after
    // the packets just read. Flush what is left (the next packet would not follow either way);
    // the loss is counted from the time-stamp gap at the next packet.
    fifo_overflows_.fetch_add(1, std::memory_order_relaxed);
    if (const IoStatus st = flush_fifo(); st != IoStatus::ok) {
      (void)fail(st);
    }
  }
  samples_.fetch_add(n_out, std::memory_order_relaxed);
  if (n_out == 0) return IoStatus::timeout;
  return IoStatus::ok;
}

hal::ImuStats Icm42688::stats() const { return detailed_stats().hal; }

Icm42688Stats Icm42688::detailed_stats() const {
  Icm42688Stats s;
  const auto r = std::memory_order_relaxed;
  s.hal.samples = samples_.load(r);
  s.hal.dropped = dropped_.load(r);
  s.hal.read_errors = read_errors_.load(r);
  s.hal.rejected = rejected_.load(r);
  s.fifo_overflows = fifo_overflows_.load(r);
  s.fifo_flushes = fifo_flushes_.load(r);
  s.empty_reads = empty_reads_.load(r);
  s.bad_headers = bad_headers_.load(r);
  s.invalid_samples = invalid_samples_.load(r);
  s.non_increasing = non_increasing_.load(r);
  s.config_checks = config_checks_.load(r);
  s.config_rewrites = config_rewrites_.load(r);
  s.resets = resets_.load(r);
  s.reinits = reinits_.load(r);
  s.edges = edges_.load(r);
  s.clock_observations = clock_observations_.load(r);
  s.clock_resets = clock_resets_.load(r);
  s.slow_count_reads = slow_count_reads_.load(r);
  s.drift_valid = drift_valid_.load(r);
  s.drift_ppm = drift_ppm_.load(r);
  s.rest.result = static_cast<RestCheckResult>(rest_result_.load(r));
  s.rest.accel_norm_mps2 = rest_accel_.load(r);
  s.rest.gyro_norm_rps = rest_gyro_.load(r);
  s.rest.samples = rest_samples_.load(r);
  return s;
}

std::unique_ptr<Icm42688> open_icm42688(const Icm42688DeviceConfig& config) {
  validate(config.imu);
  auto spi = std::make_unique<SpidevDevice>(config.spi);
  std::unique_ptr<hal::GpioEdges> edges;
  if (config.data_ready) {
    GpiodEdgesConfig g = *config.data_ready;
    g.edges = GpioEdgeKind::rising;  // INT1 active high, pulsed: one rising edge per sample
    edges = std::make_unique<GpiodEdges>(std::move(g));
  }
  return std::make_unique<Icm42688>(config.imu, std::move(spi), std::move(edges));
}

}  // namespace vio::drivers
