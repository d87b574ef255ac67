// The sweep kernel alone: values computable by hand, and exponential attenuation.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "solver/core/sweep_kernel.hpp"

using namespace ordinate;

namespace {

struct OneDimensionalSweep {
  std::vector<double> sigma_t, source, moments, x_face, y_face, z_face;
  double basis = 1.0, weight = 1.0;
  OneDimensionalSweep(std::size_t n, double sigma, double q)
      : sigma_t(n, sigma), source(n, q), moments(n, 0.0), x_face(1, 0.0), y_face(n, 0.0), z_face(n, 0.0) {}
  sweep::SweepCounters run(double omega_x, double inflow, double dx, SpatialScheme scheme) {
    x_face[0] = inflow;
    std::fill(moments.begin(), moments.end(), 0.0);
    const sweep::Block block{sigma_t.size(), 1, 1, dx, 1.0, 1.0};
    const sweep::OrdinateSweep job{{omega_x, 0.0, std::sqrt(1 - omega_x * omega_x)},
                                   sigma_t.data(), source.data(), &basis, 1, nullptr, moments.data(), nullptr, &weight, 1,
                                   x_face.data(), y_face.data(), z_face.data()};
    return sweep::sweep_block(block, job, 1, scheme);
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
  // With inflow q/sigma on all faces, the exact and discrete solutions are q/sigma.
  const std::size_t n = 4;
  std::vector<double> sigma(n * n * n, 2.0), q(n * n * n, 3.0), m(n * n * n, 0.0);
  std::vector<double> xf(n * n, 1.5), yf(n * n, 1.5), zf(n * n, 1.5);
  double basis = 1.0, w = 1.0;
  for (auto scheme : {SpatialScheme::step, SpatialScheme::diamond}) {
    std::fill(m.begin(), m.end(), 0.0);
    const sweep::OrdinateSweep job{{-0.48, 0.6, -0.64}, sigma.data(), q.data(), &basis, 1, nullptr, m.data(), nullptr, &w, 1,
                                   xf.data(), yf.data(), zf.data()};
    sweep::sweep_block({n, n, n, 0.1, 0.2, 0.3}, job, 3, scheme);
    for (double v : m) EXPECT_NEAR(v, 1.5, 1e-14);
  }
}

}  // namespace
