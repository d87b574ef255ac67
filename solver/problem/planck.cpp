#include "solver/problem/planck.hpp"

#include <cmath>
#include <numbers>

namespace ordinate {
namespace {

constexpr double kFullIntegral =
    std::numbers::pi * std::numbers::pi * std::numbers::pi * std::numbers::pi / 15.0;

/// F(x) for x < 2: x^3 sum_n B_n x^n / (n! (n + 3)) = x^3 (1/3 - x/8 + x^2/60 - ...), from
/// t/(e^t - 1) = sum B_n t^n / n! (radius of convergence 2 pi; 20 terms reach round-off).
double lower_series(double x) {
  // Direct sum of B_n x^n / (n! (n + 3)) with the even Bernoulli numbers.
  static const double bernoulli[] = {1.0,
                                     -0.5,
                                     1.0 / 6.0,
                                     0.0,
                                     -1.0 / 30.0,
                                     0.0,
                                     1.0 / 42.0,
                                     0.0,
                                     -1.0 / 30.0,
                                     0.0,
                                     5.0 / 66.0,
                                     0.0,
                                     -691.0 / 2730.0,
                                     0.0,
                                     7.0 / 6.0,
                                     0.0,
                                     -3617.0 / 510.0,
                                     0.0,
                                     43867.0 / 798.0,
                                     0.0,
                                     -174611.0 / 330.0};
  double sum = 0.0, power = 1.0, factorial = 1.0;
  for (int n = 0; n <= 20; ++n) {
    if (n > 0) factorial *= n;
    sum += bernoulli[n] * power / (factorial * (n + 3));
    power *= x;
  }
  return sum * x * x * x;
}

/// pi^4/15 - F(x) for x >= 2.
double upper_tail(double x) {
  double sum = 0.0;
  for (int n = 1; n < 200; ++n) {
    const double term = std::exp(-n * x) * (x * x * x / n + 3 * x * x / (n * n) +
                                            6 * x / (n * n * n) + 6.0 / (n * n * n * n));
    sum += term;
    if (term < 1e-17 * sum) break;
  }
  return sum;
}

double cumulative(double x) { return x < 2.0 ? lower_series(x) : kFullIntegral - upper_tail(x); }

}  // namespace

double boltzmann(Units units) { return units == Units::natural ? 1.0 : 1.380649e-23; }

double planck_bin(double nu0, double nu1, double temperature, Units units) {
  if (!(temperature > 0.0)) return 0.0;
  const PhysicalConstants pc = PhysicalConstants::of(units);
  const double k = boltzmann(units);
  const double x0 = pc.h * nu0 / (k * temperature), x1 = pc.h * nu1 / (k * temperature);
  const double kt = k * temperature;
  const double scale = 2.0 * kt * kt * kt * kt / (pc.h * pc.h * pc.h * pc.c * pc.c);
  const double integral =
      x0 >= 2.0 ? upper_tail(x0) - upper_tail(x1) : cumulative(x1) - cumulative(x0);
  return scale * integral;
}

double planck_fraction(double nu0, double nu1, double temperature, Units units) {
  if (!(temperature > 0.0)) return 0.0;
  const double x = PhysicalConstants::of(units).h / (boltzmann(units) * temperature);
  const double x0 = x * nu0, x1 = x * nu1;
  return (x0 >= 2.0 ? upper_tail(x0) - upper_tail(x1) : cumulative(x1) - cumulative(x0)) /
         kFullIntegral;
}

}  // namespace ordinate
