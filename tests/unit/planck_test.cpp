// Bin-integrated Planck radiance against quadrature and the Stefan-Boltzmann law.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "solver/core/planck.hpp"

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
    for (auto [a, b] : {std::pair{0.01, 0.5}, {0.5, 1.9}, {1.9, 2.2}, {2.0, 6.0}, {6.0, 30.0}, {0.1, 40.0}}) {
      const double exact = simpson_planck(a * t, b * t, t);
      EXPECT_NEAR(planck_bin(a * t, b * t, t, Units::natural) / exact, 1.0, 1e-10) << t << " [" << a << ", " << b << "]";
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
