// Bin-integrated Planck radiance against quadrature and the Stefan-Boltzmann law.
#include "solver/problem/planck.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

using namespace ordinate;

namespace {

double simpson_planck(double nu0, double nu1, double t) {  // natural units
  const int n = 200000;
  double sum = 0.0;
  for (int i = 0; i <= n; ++i) {
    const double nu = nu0 + (nu1 - nu0) * i / n;
    const double b = nu > 0.0 ? 2.0 * nu * nu * nu / std::expm1(nu / t) : 0.0;
    sum += b * (i == 0 || i == n ? 1.0 : (i % 2 ? 4.0 : 2.0));
  }
  return sum * (nu1 - nu0) / (3.0 * n);
}

TEST(Planck, BinIntegralsMatchQuadratureAcrossTheSeriesSwitch) {
  for (double t : {0.3, 1.0, 4.0})
    for (auto [a, b] :
         {std::pair{0.01, 0.5}, {0.5, 1.9}, {1.9, 2.2}, {2.0, 6.0}, {6.0, 30.0}, {0.1, 40.0}}) {
      const double exact = simpson_planck(a * t, b * t, t);
      EXPECT_NEAR(planck_bin(a * t, b * t, t, Units::natural) / exact, 1.0, 1e-10)
          << t << " [" << a << ", " << b << "]";
    }
}

TEST(Planck, WienTailKeepsItsDigits) {
  // Far in the tail the bin value is tiny against pi^4/15: no cancellation allowed.
  const double v = planck_bin(40.0, 40.5, 1.0, Units::natural);
  EXPECT_NEAR(v / simpson_planck(40.0, 40.5, 1.0), 1.0, 1e-9);
  EXPECT_GT(v, 0.0);
}

TEST(Planck, StefanBoltzmannInSiUnits) {
  const double t = 5772.0, sigma = 5.670374419e-8;
  const double k = 1.380649e-23, h = 6.62607015e-34;
  const double total = planck_bin(1e-6 * k * t / h, 60.0 * k * t / h, t, Units::si);
  EXPECT_NEAR(std::numbers::pi * total / (sigma * t * t * t * t), 1.0, 1e-9);
  EXPECT_EQ(planck_bin(1.0, 2.0, 0.0, Units::si), 0.0);
}

}  // namespace

TEST(Planck, FractionsOfTheEmissionAddUpAndLocateThePeak) {
  using ordinate::planck_fraction;
  using ordinate::Units;
  const double kt_h = 1.380649e-23 * 1500.0 / 6.62607015e-34;
  // 0.05 to 20 k T / h holds all but ~1e-5 (what the deck reader suggests for SI decks).
  const double held = planck_fraction(0.05 * kt_h, 20.0 * kt_h, 1500.0, Units::si);
  EXPECT_GT(held, 1.0 - 2e-5);
  EXPECT_LT(held, 1.0);
  // Split at the Wien peak x = 2.8214: the fractions add up, and 35.40 % lies below it
  // (0.353993427, midpoint rule with 2e5 intervals).
  const double below = planck_fraction(1e-9 * kt_h, 2.8214393721 * kt_h, 1500.0, Units::si);
  const double above = planck_fraction(2.8214393721 * kt_h, 60.0 * kt_h, 1500.0, Units::si);
  EXPECT_NEAR(below + above, 1.0, 1e-12);
  EXPECT_NEAR(below, 0.353993427, 1e-8);
  // The natural-units default bin 0.5 to 1.5 at T = 1 holds 8.95 %; 0.5 Hz to 1.5 Hz at 1500 K
  // none.
  EXPECT_NEAR(planck_fraction(0.5, 1.5, 1.0, Units::natural), 0.0894867491, 1e-8);
  EXPECT_LT(planck_fraction(0.5, 1.5, 1500.0, Units::si), 1e-30);
}
