// GpiodEdges / GpiodOutput on a host without GPIO chips: bad configurations and absent chips are
// refused with messages naming the chip and what was expected. The edge and output behaviour is
// tested against the kernel's gpio-sim in the qemu guest (tests/hil/gpiod_hil_test.cpp).
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "vio/drivers/gpiod/gpiod_edges.hpp"
#include "vio/drivers/gpiod/gpiod_output.hpp"

namespace vio::drivers {
namespace {

std::string message_of(const GpiodEdgesConfig& c) {
  try {
    GpiodEdges e(c);
  } catch (const std::exception& ex) {
    return ex.what();
  }
  return "";
}

TEST(GpiodConfig, RefusesEmptyAndDuplicateLines) {
  GpiodEdgesConfig c;
  c.chip = "gpiochip0";
  EXPECT_THROW(GpiodEdges{c}, std::invalid_argument);
  c.lines = {3, 4, 3};
  const std::string m = message_of(c);
  EXPECT_NE(m.find("line 3"), std::string::npos) << m;
  EXPECT_NE(m.find("twice"), std::string::npos) << m;
}

TEST(GpiodConfig, AbsentChipIsNamed) {
  GpiodEdgesConfig c;
  c.chip = "gpiochip-none-such";
  c.lines = {0};
  const std::string m = message_of(c);
  EXPECT_NE(m.find("'gpiochip-none-such'"), std::string::npos) << m;
  EXPECT_NE(m.find("not found"), std::string::npos) << m;
  c.chip = "/dev/gpiochip99";
  EXPECT_NE(message_of(c).find("/dev/gpiochip99"), std::string::npos);
  c.chip = "";
  EXPECT_THROW(GpiodEdges{c}, std::invalid_argument);
  GpiodOutputConfig o;
  o.chip = "no-such-label";
  try {
    GpiodOutput out(o);
    FAIL() << "opened a chip that does not exist";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("'no-such-label'"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace vio::drivers
