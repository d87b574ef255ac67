// Product quadrature: the moment identities every S_N code relies on.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "quadrature/gauss_legendre.hpp"
#include "quadrature/product_quadrature.hpp"
#include "quadrature/spherical_harmonics.hpp"

using ordinate::quadrature::PolarAxis;
using ordinate::quadrature::ProductQuadrature;

namespace {
constexpr double kPi = std::numbers::pi;

struct Case {
  int n_mu, n_phi;
  PolarAxis axis;
};
class ProductQuadratureTest : public ::testing::TestWithParam<Case> {};

TEST_P(ProductQuadratureTest, WeightsSumToFourPi) {
  const ProductQuadrature q(GetParam().n_mu, GetParam().n_phi, GetParam().axis);
  double sum = 0.0;
  for (const auto& o : q.ordinates()) sum += o.weight;
  EXPECT_NEAR(sum, 4.0 * kPi, 1e-13);
}

TEST_P(ProductQuadratureTest, FirstMomentVanishesAndSecondIsIsotropic) {
  const ProductQuadrature q(GetParam().n_mu, GetParam().n_phi, GetParam().axis);
  double first[3] = {0, 0, 0}, second[3][3] = {};
  for (const auto& o : q.ordinates()) {
    EXPECT_NEAR(o.omega.x * o.omega.x + o.omega.y * o.omega.y + o.omega.z * o.omega.z, 1.0, 1e-15);
    for (int i = 0; i < 3; ++i) {
      first[i] += o.weight * o.omega[i];
      for (int j = 0; j < 3; ++j) second[i][j] += o.weight * o.omega[i] * o.omega[j];
    }
  }
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(first[i], 0.0, 1e-13);
    for (int j = 0; j < 3; ++j)
      EXPECT_NEAR(second[i][j], i == j ? 4.0 * kPi / 3.0 : 0.0, 1e-13) << i << j;
  }
}

TEST_P(ProductQuadratureTest, ReflectionPartnersNegateOneComponent) {
  const ProductQuadrature q(GetParam().n_mu, GetParam().n_phi, GetParam().axis);
  for (int axis = 0; axis < 3; ++axis)
    for (std::size_t d = 0; d < q.size(); ++d) {
      const auto& a = q[d];
      const auto& b = q[q.reflected(axis, d)];
      for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(b.omega[c], c == axis ? -a.omega[c] : a.omega[c], 1e-13);
      EXPECT_DOUBLE_EQ(a.weight, b.weight);
      EXPECT_EQ(q.reflected(axis, q.reflected(axis, d)), d);
    }
}

TEST_P(ProductQuadratureTest, OrdinatesAreCellsOfTheSphere) {
  const ProductQuadrature q(GetParam().n_mu, GetParam().n_phi, GetParam().axis);
  for (const auto& o : q.ordinates()) {
    EXPECT_NEAR(o.weight, (o.mu_hi - o.mu_lo) * (o.phi_hi - o.phi_lo), 1e-14);
    EXPECT_GT(o.mu, o.mu_lo);
    EXPECT_LT(o.mu, o.mu_hi);
    EXPECT_GT(o.phi, o.phi_lo);
    EXPECT_LT(o.phi, o.phi_hi);
  }
  EXPECT_DOUBLE_EQ(q[0].mu_lo, -1.0);
  EXPECT_DOUBLE_EQ(q[q.size() - 1].mu_hi, 1.0);
}

INSTANTIATE_TEST_SUITE_P(Sets, ProductQuadratureTest,
                         ::testing::Values(Case{2, 4, PolarAxis::z}, Case{4, 8, PolarAxis::z},
                                           Case{12, 24, PolarAxis::z}, Case{16, 4, PolarAxis::x},
                                           Case{8, 16, PolarAxis::x}));

TEST(GaussLegendre, IntegratesPolynomialsOfDegreeTwoNMinusOne) {
  for (int n : {2, 5, 16, 64}) {
    const auto rule = ordinate::quadrature::gauss_legendre(n);
    for (int p = 0; p <= 2 * n - 1; ++p) {
      double sum = 0.0;
      for (int i = 0; i < n; ++i) sum += rule.weights[i] * std::pow(rule.nodes[i], p);
      EXPECT_NEAR(sum, p % 2 ? 0.0 : 2.0 / (p + 1), 1e-13) << "n=" << n << " p=" << p;
    }
  }
}

TEST(SphericalHarmonics, OrthonormalUnderAFineQuadrature) {
  const int order = 4;
  const ProductQuadrature q(16, 32);
  const int n = ordinate::quadrature::harmonic_count(order);
  std::vector<double> gram(n * n, 0.0);
  for (const auto& o : q.ordinates()) {
    const auto y = ordinate::quadrature::real_spherical_harmonics(order, o.mu, o.phi);
    for (int a = 0; a < n; ++a)
      for (int b = 0; b < n; ++b) gram[a * n + b] += o.weight * y[a] * y[b];
  }
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b)
      EXPECT_NEAR(gram[a * n + b], a == b ? 1.0 : 0.0, 1e-12) << a << "," << b;
}

TEST(SphericalHarmonics, AdditionTheoremGivesLegendrePolynomial) {
  // P_2(w.w') = 4 pi / 5 sum_m Y_2m(w) Y_2m(w').
  const double mu1 = 0.3, phi1 = 1.1, mu2 = -0.6, phi2 = 4.0;
  const auto y1 = ordinate::quadrature::real_spherical_harmonics(2, mu1, phi1);
  const auto y2 = ordinate::quadrature::real_spherical_harmonics(2, mu2, phi2);
  const double s1 = std::sqrt(1 - mu1 * mu1), s2 = std::sqrt(1 - mu2 * mu2);
  const double c = s1 * s2 * std::cos(phi1 - phi2) + mu1 * mu2;
  double sum = 0.0;
  for (int k = 4; k < 9; ++k) sum += y1[k] * y2[k];
  EXPECT_NEAR(4.0 * kPi / 5.0 * sum, 0.5 * (3 * c * c - 1), 1e-13);
}

}  // namespace
