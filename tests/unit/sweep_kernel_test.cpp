// The sweep kernel alone: values computable by hand, and exponential attenuation.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "solver/core/sweep_kernel.hpp"

using namespace ordinate;

namespace {

/// One batch of `lanes` ordinates through a slab of cells (all lanes see the same cells).
struct OneDimensionalSweep {
  std::vector<double> sigma_t, source, moments, x_face, y_face, z_face, scratch;
  double basis = 1.0, weight = 1.0;
  OneDimensionalSweep(std::size_t n, double sigma, double q)
      : sigma_t(n, sigma), source(n, q), moments(n, 0.0), x_face(1, 0.0), y_face(n, 0.0), z_face(n, 0.0),
        scratch(10, 0.0) {}
  sweep::SweepCounters run(double omega_x, double inflow, double dx, SpatialScheme scheme) {
    x_face[0] = inflow;
    std::fill(moments.begin(), moments.end(), 0.0);
    const sweep::Block block{sigma_t.size(), 1, 1, dx, 1.0, 1.0};
    const double a = std::abs(omega_x) / dx, zero = 0.0;
    sweep::BatchSweep job;
    job.lanes = 1;
    job.positive[0] = omega_x > 0.0;
    job.coefficient[0] = &a;
    job.coefficient[1] = job.coefficient[2] = &zero;
    job.sigma_t = sigma_t.data();
    job.source = source.data();
    job.source_basis = &basis;
    job.moments = moments.data();
    job.moment_basis = &weight;
    job.x_face = x_face.data();
    job.y_face = y_face.data();
    job.z_face = z_face.data();
    job.scratch = scratch.data();
    return sweep::sweep_batch(block, job, 1, scheme);
  }
};

TEST(SweepKernel, StepMatchesHandComputedCells) {
  // mu = 0.5, dx = 1, sigma_t = 1, q = 1, inflow 2:
  // psi_1 = (1 + 0.5 * 2) / 1.5 = 4/3; psi_2 = (1 + 0.5 * 4/3) / 1.5 = 10/9.
  OneDimensionalSweep s(2, 1.0, 1.0);
  s.run(0.5, 2.0, 1.0, SpatialScheme::step);
  EXPECT_NEAR(s.moments[0], 4.0 / 3.0, 1e-15);
  EXPECT_NEAR(s.moments[1], 10.0 / 9.0, 1e-15);
  EXPECT_NEAR(s.x_face[0], 10.0 / 9.0, 1e-15);
}

TEST(SweepKernel, DiamondMatchesHandComputedCellsAndSweepsBackward) {
  // Backward (mu = -0.5): enters at the right. Diamond: psi = (q + 2 a in)/(sigma + 2 a), a = 0.5.
  // Cell 1: psi = (1 + 2) / 2 = 1.5, out = 1; cell 0: psi = (1 + 1)/2 = 1, out = 1.
  OneDimensionalSweep s(2, 1.0, 1.0);
  const auto counters = s.run(-0.5, 2.0, 1.0, SpatialScheme::diamond);
  EXPECT_NEAR(s.moments[1], 1.5, 1e-15);
  EXPECT_NEAR(s.moments[0], 1.0, 1e-15);
  EXPECT_NEAR(s.x_face[0], 1.0, 1e-15);
  EXPECT_EQ(counters.negative_fixups, 0u);
}

TEST(SweepKernel, DiamondFixupKeepsOutflowNonNegativeAndBalance) {
  // Thick cell: diamond outflow 2 psi - in would be negative.
  OneDimensionalSweep s(1, 100.0, 0.0);
  const auto counters = s.run(1.0, 1.0, 1.0, SpatialScheme::diamond);
  EXPECT_EQ(counters.negative_fixups, 1u);
  EXPECT_GE(s.x_face[0], 0.0);
  // Balance: mu (out - in) / dx + sigma psi = q.
  EXPECT_NEAR(1.0 * (s.x_face[0] - 1.0) + 100.0 * s.moments[0], 0.0, 1e-14);
}

TEST(SweepKernel, PureAbsorberReproducesExponentialForEachDirection) {
  const double sigma = 2.0, length = 1.0;
  const std::size_t n = 4000;  // diamond's error is about tau^3 / (12 n^2): 4e-5 at tau = 20
  for (double mu : {1.0, 0.7, 0.3, 0.1, -0.4}) {
    OneDimensionalSweep s(n, sigma, 0.0);
    s.run(mu, 1.0, length / n, SpatialScheme::diamond);
    const double exact = std::exp(-sigma * length / std::abs(mu));
    EXPECT_NEAR(s.x_face[0] / exact, 1.0, 2e-4) << "mu = " << mu;
  }
}

TEST(SweepKernel, ThreeDimensionalUniformSolutionIsQOverSigma) {
  // With inflow q/sigma on all faces, the exact and discrete solutions are q/sigma, for
  // every lane of a batch whatever its direction cosines.
  const std::size_t n = 4;
  const int lanes = 3;
  std::vector<double> sigma(n * n * n, 2.0), q(n * n * n, 3.0), m(n * n * n, 0.0), scratch(10 * lanes);
  const double basis[lanes] = {1.0, 1.0, 1.0}, w[lanes] = {0.2, 0.3, 0.5};
  const double ax[lanes] = {0.48 / 0.1, 0.3 / 0.1, 0.9 / 0.1}, ay[lanes] = {0.6 / 0.2, 0.8 / 0.2, 0.1 / 0.2},
               az[lanes] = {0.64 / 0.3, 0.52 / 0.3, 0.42 / 0.3};
  for (auto scheme : {SpatialScheme::step, SpatialScheme::diamond}) {
    std::fill(m.begin(), m.end(), 0.0);
    std::vector<double> xf(n * n * lanes, 1.5), yf(n * n * lanes, 1.5), zf(n * n * lanes, 1.5);
    sweep::BatchSweep job;
    job.lanes = lanes;
    job.positive[0] = false, job.positive[1] = true, job.positive[2] = false;
    job.coefficient[0] = ax, job.coefficient[1] = ay, job.coefficient[2] = az;
    job.sigma_t = sigma.data();
    job.source = q.data();
    job.source_basis = basis;
    job.moments = m.data();
    job.moment_basis = w;
    job.x_face = xf.data(), job.y_face = yf.data(), job.z_face = zf.data();
    job.scratch = scratch.data();
    sweep::sweep_batch({n, n, n, 0.1, 0.2, 0.3}, job, 3, scheme);
    for (double v : m) EXPECT_NEAR(v, 1.5, 1e-14);
    for (double v : xf) EXPECT_NEAR(v, 1.5, 1e-14);
  }
}

TEST(SweepKernel, LanesOfABatchEqualTheirOwnSingleOrdinateSweeps) {
  // Lanes are independent: a batch of two directions gives each the moments it gives alone.
  const std::size_t n = 5;
  std::vector<double> sigma(n * n, 1.0), q(n * n), scratch(20);
  for (std::size_t c = 0; c < n * n; ++c) q[c] = 1.0 + 0.1 * static_cast<double>(c);
  const double ax[2] = {3.0, 1.0}, ay[2] = {1.0, 4.0}, zero[2] = {0.0, 0.0}, basis[2] = {1.0, 1.0};
  auto run = [&](int lanes, const double* a_x, const double* a_y, const double* w) {
    std::vector<double> m(n * n, 0.0), xf(n * lanes, 0.7), yf(n * lanes, 0.2), zf(n * lanes, 0.0);
    sweep::BatchSweep job;
    job.lanes = lanes;
    job.coefficient[0] = a_x, job.coefficient[1] = a_y, job.coefficient[2] = zero;
    job.sigma_t = sigma.data(), job.source = q.data(), job.source_basis = basis;
    job.moments = m.data(), job.moment_basis = w;
    job.x_face = xf.data(), job.y_face = yf.data(), job.z_face = zf.data(), job.scratch = scratch.data();
    sweep::sweep_batch({n, n, 1, 0.1, 0.1, 1.0}, job, 2, SpatialScheme::diamond);
    return m;
  };
  const double both[2] = {1.0, 1.0}, first[1] = {1.0};
  const auto together = run(2, ax, ay, both);
  const auto a = run(1, ax, ay, first), b = run(1, ax + 1, ay + 1, first);
  for (std::size_t c = 0; c < n * n; ++c) EXPECT_NEAR(together[c], a[c] + b[c], 1e-13);
}

}  // namespace
