// Whole-solver checks against exact answers (PHYSICS.md, "Analytic checks").
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "solver/core/probes.hpp"
#include "solver/problem/planck.hpp"
#include "tests/support/deck_runner.hpp"

using ordinate::testing::run_deck_text;
using namespace ordinate;

namespace {
constexpr double kPi = std::numbers::pi;

/// E_3(x) = int_0^1 exp(-x/u) u du, by composite Simpson (the integrand is smooth on [0, 1]).
double exponential_integral_3(double x) {
  const int n = 20000;
  double sum = 0.0;
  for (int i = 0; i <= n; ++i) {
    const double u = static_cast<double>(i) / n;
    const double f = u > 0.0 ? std::exp(-x / u) * u : 0.0;
    sum += f * (i == 0 || i == n ? 1.0 : (i % 2 ? 4.0 : 2.0));
  }
  return sum / (3.0 * n);
}

TEST(Analytic, InfiniteMediumIsFourPiSourceOverSigmaA) {
  // All faces reflective: G = 4 pi Q / sigma_a whatever the scattering.
  const auto run = run_deck_text(R"(
[grid]
cells = [4, 4, 4]
lower = [0, 0, 0]
upper = [1, 1, 1]
[angles]
n_mu = 4
n_phi = 8
[[region]]
sigma_a = 2.0
sigma_s = 1.5
source = 0.7
[boundary]
xmin = "reflective"
xmax = "reflective"
ymin = "reflective"
ymax = "reflective"
zmin = "reflective"
zmax = "reflective"
[solver]
tolerance = 1e-12
)");
  ASSERT_TRUE(run.result.converged) << run.result.diagnosis;
  for (double g : run.moments.incident_radiation) EXPECT_NEAR(g, 4 * kPi * 0.7 / 2.0, 1e-9);
  EXPECT_LT(std::abs(run.balance.relative_imbalance()), 1e-10);
}

TEST(Analytic, SlabTransmissionApproachesTwoE3AsAnglesAreRefined) {
  // Pure absorber, isotropic incidence on xmin: T = outflow(xmax) / inflow(xmin) -> 2 E_3(tau).
  // For each quadrature the spatial solve must reproduce the discrete transmission
  // sum w mu exp(-tau/mu) / sum w mu over mu > 0; only that converges to 2 E_3 (slowly:
  // full-range Gauss nodes integrate the half range only algebraically).
  const double tau = 1.0, exact = 2.0 * exponential_integral_3(tau);
  double previous = 1.0;
  for (int n_mu : {4, 8, 16, 32}) {
    const auto run = run_deck_text(R"(
[grid]
cells = [2000]
lower = [0]
upper = [1]
[angles]
n_phi = 4
polar_axis = "x"
[[region]]
sigma_a = 1.0
[boundary]
xmin = { isotropic = 1.0 }
[solver]
scheme = "diamond"
)",
                                   {"angles.n_mu=" + std::to_string(n_mu)});
    double in = 0.0, out = 0.0;
    for (const auto& o : run.sim->quadrature().ordinates())
      if (o.omega.x > 0)
        in += o.weight * o.omega.x, out += o.weight * o.omega.x * std::exp(-tau / o.omega.x);
    // Unit isotropic radiance enters normalized: exactly pi, whatever the quadrature.
    EXPECT_NEAR(run.balance.inflow[0], kPi, 1e-12);
    const double t = run.balance.outflow[1] / run.balance.inflow[0];
    EXPECT_NEAR(t / (out / in), 1.0, 1e-6) << "n_mu = " << n_mu;
    const double error = std::abs(t - exact);
    EXPECT_LT(error, previous) << "n_mu = " << n_mu;
    previous = error;
  }
  EXPECT_LT(previous / exact, 1e-3);
}

TEST(Analytic, BeamDecaysExponentiallyAlongItsRay) {
  const std::string deck = R"(
[grid]
cells = [400]
lower = [0]
upper = [1.5]
[angles]
n_mu = 8
n_phi = 8
[[region]]
sigma_a = 1.2
[boundary]
xmin = { beam = { direction = [0.8, 0.0, 0.6], flux = 2.0 } }
[solver]
scheme = "diamond"
)";
  // Traced (the default for a beam): along its own direction, cosine 0.8 to x.
  const auto run = run_deck_text(deck);
  ASSERT_TRUE(run.result.first_collision);
  EXPECT_NEAR(run.balance.inflow[0], 2.0, 1e-12);
  EXPECT_NEAR(run.balance.outflow[1] / 2.0, std::exp(-1.2 * 1.5 / 0.8), 1e-12);
  // Carried by discrete ordinates: the ordinates whose cosine to x is nearest the beam's;
  // that cosine sets the decay.
  const auto sn = run_deck_text(deck, {"solver.first_collision=\"off\""});
  const double mu_x = ordinate::testing::beam_carrier(sn, 0).x;
  EXPECT_NEAR(sn.balance.inflow[0], 2.0, 1e-12);
  EXPECT_NEAR(sn.balance.outflow[1] / 2.0, std::exp(-1.2 * 1.5 / mu_x), 1e-5);
}

TEST(Analytic, TwoDBeamFluxPointsTheWayAskedAndStaysInThePlane) {
  // A beam at 20 degrees to x in a 2D vacuum: no ordinate points that way (16 azimuths,
  // all tilted out of the plane), so it is split between the azimuths that bracket it and
  // their mirror images across z. The flux entering through the face, sum_d w psi_d omega_d,
  // then points exactly at 20 degrees, its normal part is the flux asked for, and no cell
  // carries a z component.
  const auto run = run_deck_text(R"(
[grid]
cells = [20, 20]
lower = [0, 0]
upper = [1, 1]
[angles]
n_mu = 4
n_phi = 16
[[region]]
sigma_a = 0.0
[boundary]
xmin = { beam = { direction = [0.9396926207859084, 0.3420201433256687, 0.0], flux = 1.5 } }
[solver]
first_collision = "off"  # the ordinates' own beam
)");
  ASSERT_TRUE(run.result.converged) << run.result.diagnosis;
  const auto& bc = run.sim->boundaries();
  const auto& quad = run.sim->quadrature();
  ASSERT_EQ(bc.beam_ordinates(0).size(), 4u);  // two azimuths, each with its mirror across z
  glm::dvec3 entering(0.0);
  std::vector<double> values(20);
  for (std::size_t d = 0; d < quad.size(); ++d) {
    bc.inflow(0, 0, d, values, false);
    entering += quad[d].weight * values[7] * quad[d].omega;
  }
  EXPECT_NEAR(entering.x, 1.5, 1e-12);
  EXPECT_NEAR(entering.y / entering.x, std::tan(20.0 * std::numbers::pi / 180.0), 1e-12);
  EXPECT_NEAR(entering.z, 0.0, 1e-14);
  EXPECT_NE(run.sim->beams()[0].find("0.00 deg from the direction asked for"), std::string::npos)
      << run.sim->beams()[0];
  EXPECT_NEAR(run.balance.inflow[0], 1.5, 1e-12);
  double worst_z = 0.0;
  for (std::size_t c = 0; c < run.moments.cells; ++c)
    worst_z = std::max(worst_z, std::abs(run.moments.irradiance[3 * c + 2]));
  EXPECT_LT(worst_z, 1e-14);
}

const char* kScatteringBox = R"(
[grid]
cells = [6, 5, 4]
lower = [0, 0, 0]
upper = [3, 2.5, 2]
[angles]
n_mu = 4
n_phi = 8
[[region]]
sigma_a = 0.3
sigma_s = 0.9
phase = { henyey_greenstein = 0.6 }
[[region]]
shape = "sphere"
center = [1.5, 1.25, 1.0]
radius = 0.8
source = 2.0
[boundary]
xmin = "reflective"
ymax = { isotropic = 0.1 }
[solver]
scheme = "diamond"
tolerance = 1e-11
scattering_order = 4
)";

TEST(Analytic, BalanceClosesToTheToleranceWithAnisotropicScattering) {
  const auto run = run_deck_text(kScatteringBox);
  ASSERT_TRUE(run.result.converged) << run.result.diagnosis;
  EXPECT_EQ(run.result.scattering_kernel, "P4 Henyey-Greenstein");
  EXPECT_GT(run.result.iterations, 3);
  EXPECT_GT(run.balance.emission, 0.0);
  EXPECT_LT(std::abs(run.balance.relative_imbalance()), 1e-9);
  // Reflective face: what leaves returns.
  EXPECT_NEAR(run.balance.inflow[0], run.balance.outflow[0], 1e-9 * run.balance.outflow[0]);
}

TEST(Analytic, PressureTraceEqualsEnergyDensityOnEveryCell) {
  const auto run = run_deck_text(kScatteringBox);
  const auto& m = run.moments;
  for (std::size_t c = 0; c < m.cells; ++c) {
    const double trace = m.pressure[9 * c] + m.pressure[9 * c + 4] + m.pressure[9 * c + 8];
    EXPECT_NEAR(trace, m.energy_density[c], 1e-14 * m.energy_density[c]);
    EXPECT_DOUBLE_EQ(m.pressure[9 * c + 1], m.pressure[9 * c + 3]);  // symmetric
  }
}

TEST(Analytic, ScatteringConservesPhotonsInAClosedBox) {
  // sigma_a = 0 in an all-reflective box has no steady state; instead check one
  // conservative step: a closed box with absorption keeps emission = absorption.
  const auto run = run_deck_text(R"(
[grid]
cells = [3, 3]
lower = [0, 0]
upper = [1, 1]
[angles]
n_mu = 6
n_phi = 12
[[region]]
sigma_a = 0.5
sigma_s = 4.0
phase = { henyey_greenstein = 0.9 }
source = "1 + x * y"
[boundary]
xmin = "reflective"
xmax = "reflective"
ymin = "reflective"
ymax = "reflective"
[solver]
tolerance = 1e-12
max_iterations = 5000
)");
  ASSERT_TRUE(run.result.converged) << run.result.diagnosis;
  EXPECT_NEAR(run.balance.absorption / run.balance.emission, 1.0, 1e-10);
}

TEST(Analytic, NonScatteringSceneSweepsOnceWithoutIterating) {
  const auto run = run_deck_text(R"(
[grid]
cells = [20]
lower = [0]
upper = [1]
[[region]]
sigma_a = 1.0
source = 1.0
[boundary]
xmin = "reflective"
)");
  EXPECT_EQ(run.result.iterations, 0);
  EXPECT_EQ(run.result.sweeps, 1);
  EXPECT_EQ(run.result.scattering_kernel, "none");
  EXPECT_TRUE(run.result.converged);
  EXPECT_LT(std::abs(run.balance.relative_imbalance()), 1e-13);
}

TEST(Analytic, ConvergedSourceIterationNeedsNoSeparateOutputSweep) {
  // Source iteration's sweep that the measured rate predicts to be the last accumulates
  // G, F, P: converged there, the solve is done. With Henyey-Greenstein the iterate has
  // harmonics the output moments lack, so one output sweep follows.
  const std::string deck = R"(
sigma_a = 0.5
sigma_s = 0.5
source = 1.0
[grid]
cells = [40]
lower = [0]
upper = [10]
[solver]
acceleration = "none"
tolerance = 1e-10
)";
  for (const std::string& phase :
       {std::string("\"isotropic\""), std::string("{ henyey_greenstein = 0.5 }")}) {
    const auto run =
        run_deck_text("[[region]]\nphase = " + phase + deck, {"solver.scattering_order=4"});
    ASSERT_TRUE(run.result.converged) << run.result.diagnosis;
    ASSERT_GT(run.result.iterations, 4);
    const bool isotropic = phase == "\"isotropic\"";
    EXPECT_EQ(run.result.sweeps, run.result.iterations + (isotropic ? 0 : 1)) << phase;
    EXPECT_LT(std::abs(run.balance.relative_imbalance()), 1e-9) << phase;
    if (!isotropic) continue;
    // The answer is the converged iterate itself.
    for (std::size_t c = 0; c < run.moments.cells; ++c)
      EXPECT_EQ(run.result.moments[c * kOutputMoments], run.result.scatter_moments[c]);
  }
}

TEST(Analytic, MultiBinProblemsAreIndependentAndAdd) {
  // Two bins whose sigma and source depend on nu; each matches its own one-bin run.
  const std::string deck = R"(
[grid]
cells = [50]
lower = [0]
upper = [2]
[angles]
n_mu = 8
n_phi = 4
polar_axis = "x"
[[region]]
sigma_a = "nu"
sigma_s = "0.5 * nu"
source = "1 / nu"
[boundary]
xmax = "reflective"
)";
  const auto both = run_deck_text(deck, {"frequency.edges=[1.0, 2.0, 4.0]"});
  const auto low = run_deck_text(deck, {"frequency.edges=[1.0, 2.0]"});
  const auto high = run_deck_text(deck, {"frequency.edges=[2.0, 4.0]"});
  for (std::size_t c = 0; c < both.moments.cells; ++c)
    EXPECT_NEAR(both.moments.incident_radiation[c],
                low.moments.incident_radiation[c] + high.moments.incident_radiation[c],
                1e-7 * both.moments.incident_radiation[c]);
}

}  // namespace

namespace {

TEST(Analytic, DirectionDependentAbsorptionDecaysEachRayAtItsOwnRate) {
  // sigma_a = 1 + 0.5 ox: the beam's ordinate decays as exp(-(1 + 0.5 w_x) L / w_x).
  const auto run = run_deck_text(R"(
[grid]
cells = [400]
lower = [0]
upper = [1.5]
[angles]
n_mu = 8
n_phi = 8
[[region]]
sigma_a = "1 + 0.5 * ox"
[boundary]
xmin = { beam = { direction = [0.8, 0.0, 0.6], flux = 2.0 } }
[solver]
scheme = "diamond"
)");
  const glm::dvec3 w = ordinate::testing::beam_carrier(run, 0);
  EXPECT_NEAR(run.balance.outflow[1] / 2.0, std::exp(-(1.0 + 0.5 * w.x) * 1.5 / w.x), 1e-5);
  EXPECT_LT(std::abs(run.balance.relative_imbalance()), 1e-12);
  // Nothing couples the ordinates: one sweep is the exact discrete answer.
  EXPECT_EQ(run.result.sweeps, 1);
  EXPECT_EQ(run.result.method, "single sweep");
}

TEST(Analytic, DirectionDependentAbsorptionKeepsThermalEquilibrium) {
  // Kirchhoff per direction: emission sigma_a(w) B balances absorption in every direction.
  const auto run = run_deck_text(R"(
[grid]
cells = [6, 5]
lower = [0, 0]
upper = [1, 1]
[angles]
inflow_flux = "quadrature"  # the wall radiance as it is: an exact discrete equilibrium
n_mu = 4
n_phi = 8
[[region]]
sigma_a = "0.5 + 0.4 * ox * oy + 0.3 * oz^2"
sigma_s = 0.7
temperature = 1.0
[boundary]
xmin = { temperature = 1.0 }
xmax = { temperature = 1.0 }
ymin = { temperature = 1.0 }
ymax = { temperature = 1.0 }
[solver]
tolerance = 1e-13
)");
  ASSERT_TRUE(run.result.converged) << run.result.diagnosis;
  const double b = planck_bin(0.5, 1.5, 1.0, Units::natural);
  for (double g : run.moments.incident_radiation) EXPECT_NEAR(g / (4 * kPi * b), 1.0, 1e-11);
  EXPECT_LT(std::abs(run.balance.relative_imbalance()), 1e-11);
}

}  // namespace

namespace {

// A beam traced by the first-collision source: in a pure absorber with a mirror at z = 1,
// a point sees the beam directly where its entry point on x = 0 lies on the face, and
// once more by its image across the mirror; each path is x / 0.8 long, so
// G = (F / 0.8) e^(-x / 0.8) times the number of lit paths, exactly, at any resolution.
constexpr const char* kMirroredBeam = R"(
[grid]
cells = [20, 2, 10]
lower = [0.0, 0.0, 0.0]
upper = [2.0, 0.2, 1.0]
[angles]
n_mu = 4
n_phi = 8
[[region]]
sigma_a = 1.0
[boundary]
xmin = { beam = { direction = [0.8, 0.0, 0.6], flux = 2.0 } }
zmax = "reflective"
[solver]
first_collision = "on"
)";

TEST(FirstCollision, TracedBeamIsExactInAnAbsorberWithAMirror) {
  const std::string deck = kMirroredBeam;
  const auto run = run_deck_text(deck);
  ASSERT_TRUE(run.result.converged) << run.result.diagnosis;
  ASSERT_TRUE(run.result.first_collision.has_value());
  const auto& grid = run.sim->grid();
  for (std::size_t k = 0; k < grid.cells(2); ++k)
    for (std::size_t i = 0; i < grid.cells(0); ++i) {
      const glm::dvec3 p = grid.cell_center(i, 0, k);
      const double direct = p.z - 0.75 * p.x, mirrored = 2.0 - p.z - 0.75 * p.x;
      const int lit = int(direct >= 0.0 && direct <= 1.0) + int(mirrored >= 0.0 && mirrored <= 1.0);
      const double exact = lit * 2.0 / 0.8 * std::exp(-p.x / 0.8);
      EXPECT_NEAR(run.moments.incident_radiation[grid.index(i, 0, k)], exact, 1e-12 * (1.0 + exact))
          << "cell " << i << ", " << k;
    }
  // The beam brings F times the face area in, whatever the ordinates.
  EXPECT_NEAR(run.balance.inflow[0], 2.0 * 0.2 * 1.0, 1e-12);
  // "auto" traces a beam in 3D, and says so; "off" gives it back to the ordinates.
  const auto automatic = run_deck_text(deck, {"solver.first_collision=auto"});
  EXPECT_TRUE(automatic.result.first_collision.has_value());
  const auto off = run_deck_text(deck, {"solver.first_collision=off"});
  EXPECT_FALSE(off.result.first_collision.has_value());
}

TEST(FirstCollision, ScatteredBeamPhotonsAreConservedByTheCollidedSolve) {
  const auto run = run_deck_text(
      kMirroredBeam, {"grid.cells=[12, 12, 12]", "grid.upper=[1.0, 1.0, 1.0]", "angles.n_mu=6",
                      "angles.n_phi=12", "region.1.sigma_a=0.5", "region.1.sigma_s=1.5",
                      "boundary.zmax=vacuum", "solver.tolerance=1e-12",
                      "boundary.xmin={ beam = { direction = [0.9, 0.3, 0.3], flux = 1.0, "
                      "lower = [0.0, 0.3, 0.3], upper = [0.0, 0.7, 0.7] } }"});
  ASSERT_TRUE(run.result.converged) << run.result.diagnosis;
  ASSERT_TRUE(run.result.first_collision.has_value());
  EXPECT_LT(std::abs(run.result.first_collision->collided_imbalance), 1e-10);
  // The uncollided part closes to the cell-centre sampling of the beam's edges.
  EXPECT_LT(std::abs(run.result.first_collision->uncollided_imbalance), 0.1);
  EXPECT_NEAR(run.balance.inflow[0], 1.0 * 0.4 * 0.4, 1e-12);
}

}  // namespace

namespace {

// An isotropic wall traced by the first-collision source: G at a point of a pure absorber
// is the wall integral of L e^(-sigma r) cos / r^2, here against a fine midpoint rule.
TEST(FirstCollision, TracedWallMatchesItsSurfaceIntegral) {
  const auto run = run_deck_text(R"(
[grid]
cells = [10, 10, 10]
lower = [0.0, 0.0, 0.0]
upper = [1.0, 1.0, 1.0]
[angles]
n_mu = 4
n_phi = 8
[[region]]
sigma_a = 0.7
[boundary]
xmin = { isotropic = 2.0 }
[solver]
first_collision = "on"
[output]
probes = [[0.3, 0.4, 0.55], [0.9, 0.1, 0.8]]
)");
  ASSERT_TRUE(run.result.converged) << run.result.diagnosis;
  ASSERT_TRUE(run.result.first_collision.has_value());
  const glm::dvec3 points[2] = {{0.3, 0.4, 0.55}, {0.9, 0.1, 0.8}};
  const MomentFields m0 = sample(run.sim->grid(), run.moments, points[0]);
  const MomentFields m1 = sample(run.sim->grid(), run.moments, points[1]);
  const double computed[2] = {m0.incident_radiation[0], m1.incident_radiation[0]};
  for (int p = 0; p < 2; ++p) {
    const glm::dvec3 x = points[p];
    const int n = 1000;
    double reference = 0.0;
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        const double y = (j + 0.5) / n, z = (k + 0.5) / n;
        const double r2 = x.x * x.x + (x.y - y) * (x.y - y) + (x.z - z) * (x.z - z),
                     r = std::sqrt(r2);
        reference += 2.0 * std::exp(-0.7 * r) * x.x / (r2 * r) / (double(n) * n);
      }
    EXPECT_NEAR(computed[p] / reference, 1.0, 2e-3) << "point " << p;
  }
  // The wall brings pi L times its area in.
  EXPECT_NEAR(run.balance.inflow[0], kPi * 2.0, 1e-12);
}

}  // namespace
