#include "vio/drivers/fake_imu.hpp"

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "scripted_wait.hpp"
#include "take_one.hpp"

namespace vio::drivers {
namespace {

// Standard gravity, m/s^2 (CGPM 1901).
constexpr double standard_gravity_mps2 = 9.80665;

bool is_finite(const hal::ImuSample& s) {
  for (std::size_t i = 0; i < 3; ++i) {
    if (!std::isfinite(s.gyro_rps[i]) || !std::isfinite(s.accel_mps2[i])) {
      return false;
    }
  }
  return true;
}

}  // namespace

FakeImu::FakeImu(hal::Clock& clock, Generator generator)
    : clock_(clock), generator_(std::move(generator)) {
  if (!generator_) {
    throw std::invalid_argument("FakeImu: the sample generator is empty");
  }
}

FakeImu::FakeImu(hal::Clock& clock, std::vector<hal::ImuSample> samples)
    : clock_(clock), script_(std::move(samples)), use_script_(true) {}

FakeImu::Generator FakeImu::stationary(std::int64_t t0_ns, std::int64_t period_ns,
                                       std::uint64_t count) {
  if (period_ns <= 0) {
    throw std::invalid_argument("FakeImu::stationary: period_ns must be > 0, got " +
                                std::to_string(period_ns));
  }
  return [t0_ns, period_ns, count](std::uint64_t k, hal::ImuSample& out) {
    if (k >= count) {
      return false;
    }
    out.t_ns = t0_ns + static_cast<std::int64_t>(k) * period_ns;
    out.gyro_rps = {0.0, 0.0, 0.0};
    out.accel_mps2 = {0.0, 0.0, standard_gravity_mps2};
    out.temperature_c = 25.0F;
    return true;
  };
}

hal::IoStatus FakeImu::start() {
  started_.store(true, std::memory_order_release);
  return hal::IoStatus::ok;
}

void FakeImu::stop() { started_.store(false, std::memory_order_release); }

bool FakeImu::load_next() {
  while (!ended_) {
    hal::ImuSample s{};
    bool got = false;
    if (use_script_) {
      if (next_k_ < script_.size()) {
        s = script_[static_cast<std::size_t>(next_k_)];
        got = true;
      }
    } else {
      got = generator_(next_k_, s);
    }
    if (!got) {
      ended_ = true;
      return false;
    }
    s.seq = next_k_++;
    // What a driver rejects rather than pass on: non-finite values and timestamps that do not
    // increase (the hal::Imu contract promises strictly increasing t_ns).
    if (!is_finite(s) || (have_last_t_ && s.t_ns <= last_t_ns_)) {
      rejected_.fetch_add(1U, std::memory_order_relaxed);
      continue;
    }
    pending_ = s;
    have_pending_ = true;
    return true;
  }
  return false;
}

hal::IoStatus FakeImu::read(std::span<hal::ImuSample> out, std::size_t& n_out,
                            std::int64_t timeout_ns) {
  n_out = 0;
  if (!started_.load(std::memory_order_acquire)) {
    return hal::IoStatus::not_started;
  }
  if (out.empty()) {
    return hal::IoStatus::bad_data;
  }
  if (!connected_.load(std::memory_order_acquire)) {
    read_errors_.fetch_add(1U, std::memory_order_relaxed);
    return hal::IoStatus::no_device;
  }
  if (detail::take_one(read_failures_pending_)) {
    read_errors_.fetch_add(1U, std::memory_order_relaxed);
    return hal::IoStatus::io_error;
  }

  return detail::wait_for_script(clock_, timeout_ns, [&](std::int64_t now) {
    // Hand over every sample that is due, up to the span's size.
    while (n_out < out.size() && (have_pending_ || load_next()) && pending_.t_ns <= now) {
      have_pending_ = false;
      if (detail::take_one(drops_pending_)) {
        dropped_.fetch_add(1U, std::memory_order_relaxed);
        continue;
      }
      last_t_ns_ = pending_.t_ns;
      have_last_t_ = true;
      out[n_out++] = pending_;
    }
    if (n_out > 0) {
      samples_.fetch_add(n_out, std::memory_order_relaxed);
      return detail::ScriptStep::done(hal::IoStatus::ok);
    }
    if (!have_pending_) {
      return detail::ScriptStep::done(hal::IoStatus::end_of_stream);
    }
    return detail::ScriptStep::wait_until(pending_.t_ns);
  });
}

hal::ImuStats FakeImu::stats() const {
  hal::ImuStats s;
  s.samples = samples_.load(std::memory_order_relaxed);
  s.dropped = dropped_.load(std::memory_order_relaxed);
  s.read_errors = read_errors_.load(std::memory_order_relaxed);
  s.rejected = rejected_.load(std::memory_order_relaxed);
  return s;
}

void FakeImu::drop_next(std::uint64_t n) noexcept {
  drops_pending_.fetch_add(n, std::memory_order_acq_rel);
}

void FakeImu::fail_next_reads(std::uint32_t n) noexcept {
  read_failures_pending_.fetch_add(n, std::memory_order_acq_rel);
}

void FakeImu::set_connected(bool connected) noexcept {
  connected_.store(connected, std::memory_order_release);
}

}  // namespace vio::drivers
