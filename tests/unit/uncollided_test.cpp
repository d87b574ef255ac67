// The uncollided integral of solver/core/uncollided.hpp against independent quadratures
// of the same integrals: fine midpoint rules with the optical depth computed analytically
// (not by walking the grid), and a fine angular rule from inside a source.
#include "solver/core/uncollided.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace ordinate {
namespace {

constexpr double kQ = 1.0 / (4.0 * std::numbers::pi);

struct Medium {
  mesh::StructuredGrid grid;
  std::vector<double> sigma, source;
};

/// Unit cells on [0, n]^3; sigma_t = a for x < 5, b beyond; a source in the cells of [lo, hi)^3.
Medium medium(std::size_t n, double a, double b, int lo, int hi) {
  Medium m{
      mesh::StructuredGrid(3, {n, n, n}, {0, 0, 0}, {double(n), double(n), double(n)}), {}, {}};
  m.sigma.resize(n * n * n);
  m.source.resize(n * n * n);
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t j = 0; j < n; ++j)
      for (std::size_t i = 0; i < n; ++i) {
        const std::size_t c = m.grid.index(i, j, k);
        m.sigma[c] = i < 5 ? a : b;
        const bool in = int(i) >= lo && int(i) < hi && int(j) >= lo && int(j) < hi &&
                        int(k) >= lo && int(k) < hi;
        m.source[c] = in ? kQ : 0.0;
      }
  return m;
}

/// Midpoint rule over the source box with tau = a (length in x < 5) + b (the rest).
double reference_G(double lo, double hi, const glm::dvec3& x, double a, double b, int n = 60) {
  double g = 0.0;
  const double h = (hi - lo) / n;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const glm::dvec3 y(lo + (i + 0.5) * h, lo + (j + 0.5) * h, lo + (k + 0.5) * h);
        const glm::dvec3 d = x - y;
        const double r = std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
        // Fraction of the segment with x < 5 (the segment is a straight line in x).
        double f = 1.0;
        if (d.x != 0.0) {
          const double t5 = std::clamp((5.0 - y.x) / d.x, 0.0, 1.0);
          f = d.x > 0.0 ? (y.x < 5.0 ? t5 : 0.0) : (y.x < 5.0 ? 1.0 : 1.0 - t5);
        } else {
          f = y.x < 5.0 ? 1.0 : 0.0;
        }
        const double tau = (a * f + b * (1.0 - f)) * r;
        g += kQ * h * h * h * std::exp(-tau) / (r * r);
      }
  return g;
}

TEST(Uncollided, FarPointThroughTwoMediaMatchesAnIndependentIntegral) {
  const Medium m = medium(16, 0.3, 0.05, 1, 3);
  const UncollidedIntegrator integrator({m.grid, 1, m.sigma, m.source, {}});
  for (const glm::dvec3 x :
       {glm::dvec3(12.5, 3.0, 2.0), glm::dvec3(9.2, 10.7, 14.1), glm::dvec3(3.5, 2.5, 9.0)}) {
    double out[10] = {};
    integrator.add_moments_at(x, 1e-3, out);
    const double reference = reference_G(1.0, 3.0, x, 0.3, 0.05);
    EXPECT_NEAR(out[0] / reference, 1.0, 2e-3) << x.x << " " << x.y << " " << x.z;
    // F points away from the source: |F| <= G, and F . (x - centre) > 0.
    const glm::dvec3 f(out[1], out[2], out[3]), away = x - glm::dvec3(2.0);
    EXPECT_GT(f.x * away.x + f.y * away.y + f.z * away.z, 0.0);
    EXPECT_LE(std::sqrt(f.x * f.x + f.y * f.y + f.z * f.z), out[0] * (1.0 + 1e-12));
    EXPECT_NEAR(out[4] + out[7] + out[9], out[0], 1e-12 * out[0]);  // tr of the omega omega moment
  }
}

TEST(Uncollided, InsideAVoidSourceMatchesTheAngularIntegralOfTheDistanceToItsSurface) {
  // G at x inside a source box in vacuum is q times the integral over directions of the
  // distance from x to the box surface: a different formula, on a fine angular rule.
  const Medium m = medium(8, 0.0, 0.0, 2, 6);
  const UncollidedIntegrator integrator({m.grid, 1, m.sigma, m.source, {}});
  const glm::dvec3 x(3.3, 4.1, 2.7);
  double out[10] = {};
  integrator.add_moments_at(x, 1e-3, out);
  double reference = 0.0;
  const int n_mu = 400, n_phi = 800;
  for (int i = 0; i < n_mu; ++i) {
    const double mu = -1.0 + (i + 0.5) * 2.0 / n_mu, s = std::sqrt(1.0 - mu * mu);
    for (int j = 0; j < n_phi; ++j) {
      const double phi = (j + 0.5) * 2.0 * std::numbers::pi / n_phi;
      const glm::dvec3 w(s * std::cos(phi), s * std::sin(phi), mu);
      double t = 1e300;
      for (int a = 0; a < 3; ++a)
        if (w[a] != 0.0) t = std::min(t, ((w[a] > 0.0 ? 6.0 : 2.0) - x[a]) / w[a]);
      reference += kQ * t * (2.0 / n_mu) * (2.0 * std::numbers::pi / n_phi);
    }
  }
  EXPECT_NEAR(out[0] / reference, 1.0, 2e-3);
}

TEST(Uncollided, AReflectiveFaceActsAsTheMirrorImageOfTheSource) {
  // A source against the reflective face x = 0 against the same source and its image
  // in a domain twice as wide, without the mirror.
  const std::size_t n = 8;
  const mesh::StructuredGrid half(3, {n, n, n}, {0, 0, 0}, {8, 8, 8}),
      full(3, {2 * n, n, n}, {-8, 0, 0}, {8, 8, 8});
  std::vector<double> sh(half.cell_count(), 0.1), qh(half.cell_count(), 0.0),
      sf(full.cell_count(), 0.1), qf(full.cell_count(), 0.0);
  for (std::size_t k = 2; k < 4; ++k)
    for (std::size_t j = 2; j < 4; ++j) {
      qh[half.index(0, j, k)] = kQ;
      qf[full.index(n - 1, j, k)] = kQ;
      qf[full.index(n, j, k)] = kQ;
    }
  const UncollidedIntegrator mirrored({half, 1, sh, qh, {true, false, false, false, false, false}});
  const UncollidedIntegrator doubled({full, 1, sf, qf, {}});
  for (const glm::dvec3 x : {glm::dvec3(0.5, 3.0, 3.0), glm::dvec3(6.0, 1.0, 7.0)}) {
    double a[10] = {}, b[10] = {};
    mirrored.add_moments_at(x, 1e-4, a);
    doubled.add_moments_at(x, 1e-4, b);
    EXPECT_NEAR(a[0] / b[0], 1.0, 2e-3);
    EXPECT_NEAR(a[2] / b[0], b[2] / b[0], 2e-3);  // F_y, along the mirror plane
  }
}

}  // namespace
}  // namespace ordinate
