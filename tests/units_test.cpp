// urcam::parse_quantity: the unit table of the command line and the job files.
#include <numbers>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "urcam/core/units.hpp"

namespace {

using urcam::parse_quantity;
using urcam::Quantity;

std::string reason(const char* text, Quantity kind) {
  try {
    (void)parse_quantity(text, kind);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "accepted";
}

TEST(Units, SpeedsTimesAndRatesConvertToSi) {
  EXPECT_DOUBLE_EQ(parse_quantity("50 mm/s", Quantity::kSpeed), 0.05);
  EXPECT_DOUBLE_EQ(parse_quantity("3 m/min", Quantity::kSpeed), 0.05);
  EXPECT_DOUBLE_EQ(parse_quantity("600mm/min", Quantity::kSpeed), 0.01);
  EXPECT_DOUBLE_EQ(parse_quantity("2 cm/s", Quantity::kSpeed), 0.02);
  EXPECT_DOUBLE_EQ(parse_quantity("1 in/s", Quantity::kSpeed), 0.0254);
  EXPECT_DOUBLE_EQ(parse_quantity("0.25", Quantity::kSpeed), 0.25);
  EXPECT_DOUBLE_EQ(parse_quantity("180 deg/s", Quantity::kAngularSpeed), std::numbers::pi);
  EXPECT_DOUBLE_EQ(parse_quantity("90 DEG/S^2", Quantity::kAngularAcceleration),
                   std::numbers::pi / 2);
  EXPECT_DOUBLE_EQ(parse_quantity("15 rad/s^2", Quantity::kAngularAcceleration), 15.0);
  EXPECT_DOUBLE_EQ(parse_quantity("360 deg/s^3", Quantity::kAngularJerk), 2.0 * std::numbers::pi);
  EXPECT_DOUBLE_EQ(parse_quantity("100 rad/s^3", Quantity::kAngularJerk), 100.0);
  EXPECT_DOUBLE_EQ(parse_quantity("8 ms", Quantity::kTime), 0.008);
  EXPECT_DOUBLE_EQ(parse_quantity("2 min", Quantity::kTime), 120.0);
  // 90 deg is exactly pi/2 (not 90 * (pi/180) rounded twice).
  EXPECT_EQ(parse_quantity("90 deg", Quantity::kAngle), std::numbers::pi / 2);
}

TEST(Units, WrongOrUnknownUnitsNameTheKind) {
  EXPECT_EQ(reason("20 mn", Quantity::kLength),
            "has unknown unit 'mn'; expected a length (m, mm, cm, in)");
  EXPECT_EQ(reason("50 mm", Quantity::kSpeed),
            "has unit 'mm', a length; expected a speed (m/s, mm/s, cm/s, m/min, mm/min, in/s)");
  EXPECT_EQ(reason("5 deg/s", Quantity::kAngle),
            "has unit 'deg/s', an angular speed; expected an angle (rad, deg)");
  EXPECT_EQ(reason("1/s", Quantity::kSpeed), "is not a number");
  EXPECT_EQ(reason("nan", Quantity::kSpeed), "is not finite");
  EXPECT_EQ(reason("", Quantity::kTime), "is empty");
  EXPECT_EQ(reason("2e6 m", Quantity::kLength), "is out of range (limit +-1e6 m)");
}

}  // namespace
