// Plain data types and helpers of hal/: status names, CAN length rules (ISO 11898-1 DLC coding),
// pixel sizes, and that the interfaces stay abstract.
#include <gtest/gtest.h>

#include <cstring>
#include <set>
#include <string>
#include <type_traits>

#include "vio/hal/camera.hpp"
#include "vio/hal/can_bus.hpp"
#include "vio/hal/clock.hpp"
#include "vio/hal/gpio_edges.hpp"
#include "vio/hal/imu.hpp"
#include "vio/hal/status.hpp"

namespace vio::hal {
namespace {

static_assert(std::is_abstract_v<Imu>);
static_assert(std::is_abstract_v<Camera>);
static_assert(std::is_abstract_v<CanBus>);
static_assert(std::is_abstract_v<GpioEdges>);
static_assert(std::is_abstract_v<GpioOutput>);
static_assert(std::is_abstract_v<Clock>);
static_assert(std::has_virtual_destructor_v<Imu> && std::has_virtual_destructor_v<Camera> &&
              std::has_virtual_destructor_v<CanBus> && std::has_virtual_destructor_v<Clock>);
static_assert(std::is_trivially_copyable_v<ImuSample> && std::is_trivially_copyable_v<Frame> &&
              std::is_trivially_copyable_v<CanFrame> && std::is_trivially_copyable_v<GpioEdge>);
static_assert(std::string_view(to_string(IoStatus::timeout)) == "timeout");  // constexpr

TEST(IoStatus, EveryValueHasADistinctName) {
  const IoStatus all[] = {IoStatus::ok,          IoStatus::timeout,     IoStatus::would_block,
                          IoStatus::no_device,   IoStatus::io_error,    IoStatus::bad_data,
                          IoStatus::not_started, IoStatus::end_of_stream, IoStatus::unsupported};
  std::set<std::string> names;
  for (IoStatus s : all) {
    const std::string name = to_string(s);
    EXPECT_NE(name, "unknown");
    EXPECT_FALSE(name.empty());
    names.insert(name);
  }
  EXPECT_EQ(names.size(), std::size(all));
  EXPECT_STREQ(to_string(IoStatus::end_of_stream), "end_of_stream");
  EXPECT_STREQ(to_string(static_cast<IoStatus>(200)), "unknown");
}

TEST(CanFrameLength, ClassicAllowsZeroToEightOnly) {
  for (std::size_t len = 0; len <= 255; ++len) {
    EXPECT_EQ(is_valid_can_len(len, false), len <= 8) << "len " << len;
  }
}

TEST(CanFrameLength, FdAllowsTheDlcSetOnly) {
  const std::set<std::size_t> valid = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};
  for (std::size_t len = 0; len <= 255; ++len) {
    EXPECT_EQ(is_valid_can_len(len, true), valid.count(len) == 1) << "len " << len;
  }
}

TEST(CanFrameLength, DlcCodingRoundTrips) {
  const std::uint8_t fd_len[16] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};
  for (std::uint8_t dlc = 0; dlc < 16; ++dlc) {
    EXPECT_EQ(can_dlc_to_len(dlc, true), fd_len[dlc]);
    EXPECT_EQ(can_dlc_to_len(dlc, false), dlc <= 8 ? dlc : 8);
    const auto back = can_len_to_dlc(fd_len[dlc], true);
    ASSERT_TRUE(back.has_value());
    EXPECT_EQ(*back, dlc);
  }
  EXPECT_EQ(can_dlc_to_len(0x1F, true), 64);  // only the low 4 bits count
  EXPECT_FALSE(can_len_to_dlc(9, false).has_value());
  EXPECT_FALSE(can_len_to_dlc(13, true).has_value());
  EXPECT_FALSE(can_len_to_dlc(65, true).has_value());
}

TEST(CanFrameLength, FdPaddingRoundsUpToTheNextValidLength) {
  EXPECT_EQ(can_fd_padded_len(0), 0);
  EXPECT_EQ(can_fd_padded_len(8), 8);
  EXPECT_EQ(can_fd_padded_len(9), 12);
  EXPECT_EQ(can_fd_padded_len(13), 16);
  EXPECT_EQ(can_fd_padded_len(25), 32);
  EXPECT_EQ(can_fd_padded_len(33), 48);
  EXPECT_EQ(can_fd_padded_len(49), 64);
  EXPECT_EQ(can_fd_padded_len(64), 64);
  EXPECT_FALSE(can_fd_padded_len(65).has_value());
}

TEST(CanFrameValidity, IdentifierWidthLengthAndBrs) {
  CanFrame f{};
  EXPECT_TRUE(is_valid_can_frame(f));
  f.id = can_std_id_max;
  EXPECT_TRUE(is_valid_can_frame(f));
  f.id = can_std_id_max + 1U;
  EXPECT_FALSE(is_valid_can_frame(f)) << "11-bit id overflow";
  f.extended = true;
  EXPECT_TRUE(is_valid_can_frame(f));
  f.id = can_ext_id_max;
  EXPECT_TRUE(is_valid_can_frame(f));
  f.id = can_ext_id_max + 1U;
  EXPECT_FALSE(is_valid_can_frame(f)) << "29-bit id overflow";

  CanFrame g{};
  g.len = 12;
  EXPECT_FALSE(is_valid_can_frame(g)) << "12 bytes need FD";
  g.fd = true;
  EXPECT_TRUE(is_valid_can_frame(g));
  g.brs = true;
  EXPECT_TRUE(is_valid_can_frame(g));
  g.fd = false;
  g.len = 8;
  EXPECT_FALSE(is_valid_can_frame(g)) << "BRS only exists on FD frames";
}

TEST(CanErrorState, Names) {
  EXPECT_STREQ(to_string(CanErrorState::active), "active");
  EXPECT_STREQ(to_string(CanErrorState::bus_off), "bus_off");
  EXPECT_STREQ(to_string(CanErrorState::down), "down");
}

TEST(PixelFormat, BytesPerPixel) {
  EXPECT_EQ(bytes_per_pixel(PixelFormat::grey8), 1U);
  EXPECT_EQ(bytes_per_pixel(PixelFormat::y10), 2U);
  EXPECT_EQ(bytes_per_pixel(PixelFormat::y16), 2U);
  EXPECT_EQ(bytes_per_pixel(PixelFormat::yuyv), 2U);
}

TEST(PlainTypes, DefaultsAreZeroed) {
  const ImuSample s{};
  EXPECT_EQ(s.t_ns, 0);
  EXPECT_EQ(s.gyro_rps[2], 0.0);
  const CanFrame f{};
  for (std::uint8_t b : f.data) {
    EXPECT_EQ(b, 0);
  }
  const Frame fr{};
  EXPECT_EQ(fr.data, nullptr);
  EXPECT_EQ(fr.info.gain, 1.0F);
}

// An interface without the optional controls reports them unsupported.
class MinimalCamera final : public Camera {
 public:
  IoStatus start() override { return IoStatus::ok; }
  void stop() override {}
  IoStatus acquire(Frame& /*out*/, std::int64_t /*timeout_ns*/) override {
    return IoStatus::timeout;
  }
  void release(std::uint32_t /*buffer_index*/) override {}
  CameraStats stats() const override { return {}; }
};

TEST(Camera, OptionalControlsDefaultToUnsupported) {
  MinimalCamera cam;
  Camera& c = cam;
  EXPECT_EQ(c.set_exposure_us(1000), IoStatus::unsupported);
  EXPECT_EQ(c.set_gain(2.0F), IoStatus::unsupported);
}

}  // namespace
}  // namespace vio::hal
