#include "quadrature/spherical_harmonics.hpp"

#include <cmath>
#include <numbers>

namespace ordinate::quadrature {

std::vector<double> real_spherical_harmonics(int order, double mu, double phi) {
  const int n = order + 1;
  // Associated Legendre functions P_l^m(mu), m >= 0, without the Condon-Shortley phase.
  std::vector<double> p(n * n, 0.0);
  auto P = [&](int l, int m) -> double& { return p[l * n + m]; };
  const double s = std::sqrt(std::max(0.0, 1.0 - mu * mu));
  P(0, 0) = 1.0;
  for (int m = 1; m <= order; ++m) P(m, m) = P(m - 1, m - 1) * (2.0 * m - 1.0) * s;
  for (int m = 0; m < order; ++m) P(m + 1, m) = mu * (2.0 * m + 1.0) * P(m, m);
  for (int m = 0; m <= order; ++m)
    for (int l = m + 2; l <= order; ++l)
      P(l, m) = ((2.0 * l - 1.0) * mu * P(l - 1, m) - (l + m - 1.0) * P(l - 2, m)) / (l - m);

  std::vector<double> y(harmonic_count(order));
  for (int l = 0; l <= order; ++l) {
    for (int m = 0; m <= l; ++m) {
      double ratio = 1.0;  // (l - m)! / (l + m)!
      for (int k = l - m + 1; k <= l + m; ++k) ratio /= k;
      const double norm = std::sqrt((2.0 * l + 1.0) / (4.0 * std::numbers::pi) * ratio);
      if (m == 0) {
        y[l * l + l] = norm * P(l, 0);
      } else {
        y[l * l + l + m] = std::numbers::sqrt2 * norm * P(l, m) * std::cos(m * phi);
        y[l * l + l - m] = std::numbers::sqrt2 * norm * P(l, m) * std::sin(m * phi);
      }
    }
  }
  return y;
}

}  // namespace ordinate::quadrature
