#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "offroad/core/math.hpp"
#include "offroad_test_data.hpp"

namespace {

TEST(WrapAngle, MatchesRemainderReferenceOnRandomAngles) {
  const unsigned seed = 20261213;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> angle(-100.0, 100.0);
  for (int i = 0; i < 10000; ++i) {
    const double a = angle(rng);
    const double w = offroad::wrap_angle(a);
    EXPECT_GE(w, -offroad::kPi<double>);
    EXPECT_LT(w, offroad::kPi<double>);
    // Same angle: the difference is a whole number of turns.
    const double turns = (a - w) / (2.0 * offroad::kPi<double>);
    EXPECT_NEAR(turns, std::round(turns), 1e-9) << "angle " << a;
    // Against the independent reference std::remainder (range [-pi, pi]).
    const double ref = std::remainder(a, 2.0 * offroad::kPi<double>);
    if (std::abs(std::abs(ref) - offroad::kPi<double>) > 1e-9) {
      EXPECT_NEAR(w, ref, 1e-9);
    }
  }
}

TEST(WrapAngle, FloatAcrossPi) {
  EXPECT_NEAR(offroad::wrap_angle(3.2f), 3.2f - 2.0f * offroad::kPi<float>, 1e-6f);
  EXPECT_NEAR(offroad::wrap_angle(-3.2f), -3.2f + 2.0f * offroad::kPi<float>, 1e-6f);
  EXPECT_FLOAT_EQ(offroad::wrap_angle(0.5f), 0.5f);
}

TEST(FloorToInt, MatchesStdFloorIncludingNegativesAndIntegers) {
  const unsigned seed = 7;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> value(-1e5f, 1e5f);
  for (int i = 0; i < 100000; ++i) {
    const float v = value(rng);
    EXPECT_EQ(offroad::floor_to_int(v), static_cast<int>(std::floor(v))) << v;
  }
  for (float v : {-2.0f, -1.0f, -0.5f, -0.0f, 0.0f, 0.5f, 1.0f, 2.0f, -1e-7f}) {
    EXPECT_EQ(offroad::floor_to_int(v), static_cast<int>(std::floor(v))) << v;
  }
}

TEST(PositiveMod, AlwaysInRange) {
  for (int v = -50; v <= 50; ++v) {
    const int m = offroad::positive_mod(v, 7);
    EXPECT_GE(m, 0);
    EXPECT_LT(m, 7);
    EXPECT_EQ((v - m) % 7, 0);
  }
}

}  // namespace
