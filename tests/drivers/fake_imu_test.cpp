// FakeImu honours the hal::Imu contract: statuses, waiting through the clock, batches in time
// order, counters, and injected faults.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "vio/drivers/fake_clock.hpp"
#include "vio/drivers/fake_imu.hpp"

namespace vio::drivers {
namespace {

constexpr std::int64_t ms = 1'000'000;

class FakeImuTest : public ::testing::Test {
 protected:
  FakeClock clock{0};
  // 200 Hz, 100 samples: t = 0, 5, 10, ... 495 ms.
  FakeImu fake{clock, FakeImu::stationary(0, 5 * ms, 100)};
  hal::Imu& imu = fake;
  std::array<hal::ImuSample, 16> buf{};
  std::size_t n = 99;
};

TEST_F(FakeImuTest, ReadBeforeStartIsNotStarted) {
  EXPECT_EQ(imu.read(buf, n, 0), hal::IoStatus::not_started);
  EXPECT_EQ(n, 0U);
}

TEST_F(FakeImuTest, EmptySpanIsBadData) {
  ASSERT_EQ(imu.start(), hal::IoStatus::ok);
  EXPECT_EQ(imu.read(std::span<hal::ImuSample>{}, n, 0), hal::IoStatus::bad_data);
  EXPECT_EQ(n, 0U);
}

TEST_F(FakeImuTest, DeliversOnlyWhatIsDueInTimeOrder) {
  ASSERT_EQ(imu.start(), hal::IoStatus::ok);
  ASSERT_EQ(imu.read(buf, n, 0), hal::IoStatus::ok);
  ASSERT_EQ(n, 1U);
  EXPECT_EQ(buf[0].t_ns, 0);
  EXPECT_EQ(buf[0].seq, 0U);
  EXPECT_DOUBLE_EQ(buf[0].accel_mps2[2], 9.80665);
  EXPECT_DOUBLE_EQ(buf[0].gyro_rps[0], 0.0);

  clock.advance_ns(22 * ms);
  ASSERT_EQ(imu.read(buf, n, 0), hal::IoStatus::ok);
  ASSERT_EQ(n, 4U);
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_EQ(buf[i].seq, i + 1U);
    EXPECT_EQ(buf[i].t_ns, static_cast<std::int64_t>(i + 1U) * 5 * ms);
  }
  EXPECT_EQ(clock.now_ns(), 22 * ms) << "no sleep when samples were due";
  EXPECT_EQ(imu.stats().samples, 5U);
}

TEST_F(FakeImuTest, BatchIsLimitedBySpanAndTheRestFollows) {
  ASSERT_EQ(imu.start(), hal::IoStatus::ok);
  clock.advance_ns(100 * ms);  // samples 0..20 due
  std::array<hal::ImuSample, 8> small{};
  ASSERT_EQ(imu.read(small, n, 0), hal::IoStatus::ok);
  EXPECT_EQ(n, 8U);
  EXPECT_EQ(small[7].seq, 7U);
  ASSERT_EQ(imu.read(buf, n, 0), hal::IoStatus::ok);
  EXPECT_EQ(n, 13U);
  EXPECT_EQ(buf[0].seq, 8U);
  EXPECT_EQ(buf[12].seq, 20U);
}

TEST_F(FakeImuTest, TimesOutAtTheDeadlineOrWaitsForTheNextSample) {
  ASSERT_EQ(imu.start(), hal::IoStatus::ok);
  ASSERT_EQ(imu.read(buf, n, 0), hal::IoStatus::ok);  // sample 0
  clock.set_ns(1 * ms);
  EXPECT_EQ(imu.read(buf, n, 0), hal::IoStatus::timeout) << "poll with nothing due";
  EXPECT_EQ(n, 0U);
  EXPECT_EQ(imu.read(buf, n, 2 * ms), hal::IoStatus::timeout);
  EXPECT_EQ(clock.now_ns(), 3 * ms) << "waited the whole timeout";
  ASSERT_EQ(imu.read(buf, n, 10 * ms), hal::IoStatus::ok);
  EXPECT_EQ(n, 1U) << "waits for the first sample only";
  EXPECT_EQ(buf[0].t_ns, 5 * ms);
  EXPECT_EQ(clock.now_ns(), 5 * ms) << "woke when the sample arrived";
}

TEST_F(FakeImuTest, EndOfStreamAfterTheScript) {
  ASSERT_EQ(imu.start(), hal::IoStatus::ok);
  clock.advance_ns(10'000 * ms);
  std::size_t total = 0;
  hal::IoStatus st = hal::IoStatus::ok;
  while ((st = imu.read(buf, n, 0)) == hal::IoStatus::ok) {
    total += n;
  }
  EXPECT_EQ(st, hal::IoStatus::end_of_stream);
  EXPECT_EQ(total, 100U);
  EXPECT_EQ(imu.read(buf, n, 5 * ms), hal::IoStatus::end_of_stream);
  EXPECT_EQ(imu.stats().samples, 100U);
}

TEST_F(FakeImuTest, InjectedDropsShowAsSeqGapAndCount) {
  ASSERT_EQ(imu.start(), hal::IoStatus::ok);
  ASSERT_EQ(imu.read(buf, n, 0), hal::IoStatus::ok);  // seq 0
  fake.drop_next(3);
  clock.advance_ns(30 * ms);  // samples 1..6 due; 1..3 lost
  ASSERT_EQ(imu.read(buf, n, 0), hal::IoStatus::ok);
  ASSERT_EQ(n, 3U);
  EXPECT_EQ(buf[0].seq, 4U);
  EXPECT_EQ(buf[2].seq, 6U);
  EXPECT_EQ(imu.stats().dropped, 3U);
  EXPECT_EQ(imu.stats().samples, 4U);
}

TEST_F(FakeImuTest, InjectedReadErrorsAndUnplugging) {
  ASSERT_EQ(imu.start(), hal::IoStatus::ok);
  fake.fail_next_reads(2);
  EXPECT_EQ(imu.read(buf, n, 0), hal::IoStatus::io_error);
  EXPECT_EQ(imu.read(buf, n, 0), hal::IoStatus::io_error);
  EXPECT_EQ(imu.read(buf, n, 0), hal::IoStatus::ok);
  fake.set_connected(false);
  EXPECT_EQ(imu.read(buf, n, 0), hal::IoStatus::no_device);
  EXPECT_EQ(n, 0U);
  fake.set_connected(true);
  clock.advance_ns(5 * ms);
  EXPECT_EQ(imu.read(buf, n, 0), hal::IoStatus::ok);
  EXPECT_EQ(buf[0].seq, 1U) << "nothing lost while unplugged in this fake";
  EXPECT_EQ(imu.stats().read_errors, 3U);
}

TEST_F(FakeImuTest, StopMakesReadsNotStarted) {
  ASSERT_EQ(imu.start(), hal::IoStatus::ok);
  imu.stop();
  EXPECT_EQ(imu.read(buf, n, 0), hal::IoStatus::not_started);
  ASSERT_EQ(imu.start(), hal::IoStatus::ok);
  EXPECT_EQ(imu.read(buf, n, 0), hal::IoStatus::ok);
}

TEST(FakeImu, PreloadedScriptRejectsWhatADriverWould) {
  FakeClock clock(0);
  std::vector<hal::ImuSample> script(6);
  const std::int64_t t[6] = {10, 20, 20, 15, 30, 40};  // 20 repeated and 15 going back
  for (std::size_t i = 0; i < script.size(); ++i) {
    script[i].t_ns = t[i];
    script[i].seq = 777;  // overwritten by the fake
    script[i].accel_mps2 = {1.0, 2.0, 3.0};
  }
  script[4].gyro_rps[1] = std::numeric_limits<double>::quiet_NaN();
  FakeImu fake(clock, script);
  ASSERT_EQ(fake.start(), hal::IoStatus::ok);
  clock.set_ns(100);
  std::array<hal::ImuSample, 8> buf{};
  std::size_t n = 0;
  ASSERT_EQ(fake.read(buf, n, 0), hal::IoStatus::ok);
  ASSERT_EQ(n, 3U);
  EXPECT_EQ(buf[0].t_ns, 10);
  EXPECT_EQ(buf[1].t_ns, 20);
  EXPECT_EQ(buf[2].t_ns, 40);
  EXPECT_EQ(buf[0].seq, 0U);
  EXPECT_EQ(buf[2].seq, 5U);
  EXPECT_DOUBLE_EQ(buf[1].accel_mps2[1], 2.0);
  EXPECT_EQ(fake.stats().rejected, 3U);
  EXPECT_EQ(fake.read(buf, n, 0), hal::IoStatus::end_of_stream);
}

TEST(FakeImu, RejectsAnEmptyGeneratorAndBadPeriod) {
  FakeClock clock;
  EXPECT_THROW(FakeImu(clock, FakeImu::Generator{}), std::invalid_argument);
  EXPECT_THROW(FakeImu::stationary(0, 0, 10), std::invalid_argument);
}

}  // namespace
}  // namespace vio::drivers
