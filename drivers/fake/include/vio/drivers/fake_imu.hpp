#pragma once
// FakeImu: a scripted hal::Imu for host tests. Sample k of the script becomes readable once the
// clock reaches its t_ns; read() waits for it through hal::Clock::sleep_until_ns (instant with a
// FakeClock). Faults (lost samples, failed reads, unplugging) are injected from any thread.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "vio/hal/clock.hpp"
#include "vio/hal/imu.hpp"

namespace vio::drivers {

class FakeImu final : public hal::Imu {
 public:
  // Writes script sample k into out and returns true, or returns false to end the stream.
  // FakeImu sets out.seq = k itself. Called only from read(); it must not allocate.
  using Generator = std::function<bool(std::uint64_t k, hal::ImuSample& out)>;

  // Generated script. Throws std::invalid_argument for an empty generator.
  FakeImu(hal::Clock& clock, Generator generator);
  // Preloaded finite script (copied here, before start). Sample seq fields are overwritten by k.
  FakeImu(hal::Clock& clock, std::vector<hal::ImuSample> samples);

  // A device at rest and level: zero rate, specific force +g along +z_i (w has gravity along
  // -z), 25 C; sample k at t0_ns + k * period_ns, count samples. Throws for period_ns <= 0.
  static Generator stationary(std::int64_t t0_ns, std::int64_t period_ns, std::uint64_t count);

  [[nodiscard]] hal::IoStatus start() override;
  void stop() override;
  [[nodiscard]] hal::IoStatus read(std::span<hal::ImuSample> out, std::size_t& n_out,
                                   std::int64_t timeout_ns) override;
  [[nodiscard]] hal::ImuStats stats() const override;

  // Fault injection; any thread; applies from the next read().
  // Loses the next n samples that would be delivered (a FIFO overflow): a seq gap, dropped += n.
  void drop_next(std::uint64_t n) noexcept;
  // The next n reads return io_error (read_errors += n).
  void fail_next_reads(std::uint32_t n) noexcept;
  // Unplugged: reads return no_device until reconnected.
  void set_connected(bool connected) noexcept;

 private:
  // Makes pending_ the next script sample that passes the checks a driver makes; false at the
  // end of the script.
  bool load_next();

  hal::Clock& clock_;
  Generator generator_;
  std::vector<hal::ImuSample> script_;
  bool use_script_ = false;

  // Reader-thread state.
  std::uint64_t next_k_ = 0;
  hal::ImuSample pending_{};
  bool have_pending_ = false;
  bool ended_ = false;
  bool have_last_t_ = false;
  std::int64_t last_t_ns_ = 0;

  std::atomic<bool> started_{false};
  std::atomic<bool> connected_{true};
  std::atomic<std::uint64_t> drops_pending_{0};
  std::atomic<std::uint32_t> read_failures_pending_{0};

  std::atomic<std::uint64_t> samples_{0};
  std::atomic<std::uint64_t> dropped_{0};
  std::atomic<std::uint64_t> read_errors_{0};
  std::atomic<std::uint64_t> rejected_{0};
};

}  // namespace vio::drivers
