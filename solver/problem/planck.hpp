#pragma once
// Black-body radiance integrated over a frequency bin:
//   B_bin(T) = int_{nu0}^{nu1} 2 h nu^3 / c^2 / (exp(h nu / k T) - 1) dnu
//            = 2 k^4 T^4 / (h^3 c^2) [F(x1) - F(x0)],  x = h nu / (k T),
// F(x) = int_0^x t^3 / (e^t - 1) dt, by its power series below x = 2 and by the tail
// pi^4/15 - F(x) = sum_n e^{-n x} (x^3/n + 3 x^2/n^2 + 6 x/n^3 + 6/n^4) above, so that
// narrow bins far in the Wien tail lose no digits to cancellation.

#include "solver/problem/scene.hpp"

namespace ordinate {

/// Boltzmann's constant in the deck's units (1 in natural units).
double boltzmann(Units units);

/// B integrated over [nu0, nu1] at temperature T (>= 0; 0 gives 0).
double planck_bin(double nu0, double nu1, double temperature, Units units);

/// The fraction of a black body's emission at T that falls in [nu0, nu1] (0 to 1):
/// [F(x1) - F(x0)] / (pi^4 / 15), independent of the unit system.
double planck_fraction(double nu0, double nu1, double temperature, Units units);

}  // namespace ordinate
