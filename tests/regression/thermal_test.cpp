// Thermal emission: an isothermal enclosure with black walls holds L = B_nu(T) exactly,
// whatever the absorption, scattering and geometry (PHYSICS.md; eta = 1 here).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "solver/io/deck_reader.hpp"
#include "solver/problem/planck.hpp"
#include "tests/support/deck_runner.hpp"

using namespace ordinate;

namespace {

TEST(Thermal, IsothermalEnclosureHoldsPlanckInEveryBinToRoundOff) {
  for (const char* dims : {"1", "2", "3"}) {
    const int d = dims[0] - '0';
    std::string cells = "[", lower = "[", upper = "[", walls;
    for (int a = 0; a < d; ++a) {
      cells += std::string(a ? ", " : "") + "5";
      lower += std::string(a ? ", " : "") + "0.0";
      upper += std::string(a ? ", " : "") + "2.0";
      walls += std::string("xyz").substr(a, 1) + "min = { temperature = 1.3 }\n" +
               std::string("xyz").substr(a, 1) + "max = { temperature = 1.3 }\n";
    }
    const auto run =
        ordinate::testing::run_deck_text("[grid]\ncells = " + cells + "]\nlower = " + lower +
                                         "]\nupper = " + upper + "]\n" + R"(
[angles]
inflow_flux = "quadrature"  # the wall radiance as it is: an exact discrete equilibrium
n_mu = 4
n_phi = 8
[frequency]
min = 0.1
max = 20.0
bins = 6
spacing = "log"
[[region]]
sigma_a = "0.2 + x * nu"
sigma_s = 0.7
phase = { henyey_greenstein = 0.5 }
temperature = 1.3
[boundary]
)" + walls + R"(
[solver]
scheme = "diamond"
tolerance = 1e-13
scattering_order = 3
[output]
per_bin = true
)");
    ASSERT_TRUE(run.result.converged) << run.result.diagnosis;
    const auto& bins = run.sim->bins();
    for (std::size_t g = 0; g < bins.count(); ++g) {
      const double b = planck_bin(bins.edges[g], bins.edges[g + 1], 1.3, Units::natural);
      for (std::size_t c = 0; c < run.moments.cells; ++c)
        ASSERT_NEAR(run.moments.bin_incident_radiation[g * run.moments.cells + c] /
                        (4.0 * std::numbers::pi * b),
                    1.0, 1e-11)
            << d << "D bin " << g << " cell " << c;
    }
    for (double f : run.moments.irradiance) EXPECT_NEAR(f, 0.0, 1e-11);
    EXPECT_LT(std::abs(run.balance.relative_imbalance()), 1e-11);
  }
}

// A cold grey absorber behind a black wall at T = 2 (x = 0); the far face is vacuum.
constexpr const char* kHotWallSlab = R"(
[grid]
cells = [50]
lower = [0.0]
upper = [5.0]
[angles]
n_mu = 8
n_phi = 4
polar_axis = "x"
[[region]]
sigma_a = 1.0
[boundary]
xmin = { temperature = 2.0 }
)";

TEST(Thermal, HotWallHeatsAColdSlabTowardItsTemperature) {
  // Thick grey slab, one black wall at T, the other vacuum: G falls from ~ 4 pi B / 2 at
  // the hot wall and stays positive and below the wall's equilibrium value.
  const auto run = ordinate::testing::run_deck_text(kHotWallSlab);
  const double b = planck_bin(0.5, 1.5, 2.0, Units::natural);
  const auto& g = run.moments.incident_radiation;
  for (std::size_t c = 1; c < g.size(); ++c) EXPECT_LT(g[c], g[c - 1]);
  EXPECT_LT(g[0], 4.0 * std::numbers::pi * b);
  EXPECT_GT(g.back(), 0.0);
  // The wall's inflow is normalized: exactly pi B on any quadrature.
  EXPECT_NEAR(run.balance.inflow[0], std::numbers::pi * b, 1e-12 * b);
}

}  // namespace

TEST(Thermal, HotWallFollowsTheQuadratureLawAtTheSchemesOrder) {
  // A cold absorber behind a black wall: each incoming ordinate carries s B e^(-sigma x / mu)
  // (s = pi / sum_(mu > 0) w mu normalizes the wall's flux to pi B), so the cell average of G
  // is exactly sum_(mu > 0) w s B (mu / sigma h)(e^(-sigma x_l / mu) - e^(-sigma x_r / mu)),
  // the law the quadrature makes exact. Its difference from the
  // computed G falls as h (step) and h^2 (diamond) under grid refinement.
  const double b = planck_bin(0.5, 1.5, 2.0, Units::natural);
  for (const char* scheme : {"step", "diamond"}) {
    std::vector<double> errors;
    for (int n : {20, 40, 80, 160}) {
      const auto run = ordinate::testing::run_deck_text(
          kHotWallSlab, {"grid.cells=[" + std::to_string(n) + "]", "grid.upper=[2.0]",
                         "angles.n_mu=4", std::string("solver.scheme=") + scheme});
      const double h = 2.0 / n;
      double half_range = 0.0;
      for (const auto& o : run.sim->quadrature().ordinates())
        if (o.omega.x > 0) half_range += o.weight * o.omega.x;
      const double sb = std::numbers::pi / half_range * b;
      double worst = 0.0;
      for (int c = 0; c < n; ++c) {
        double exact = 0.0;
        for (const auto& o : run.sim->quadrature().ordinates()) {
          const double mu = o.omega.x;
          if (mu > 0)
            exact += o.weight * sb * mu / h * (std::exp(-c * h / mu) - std::exp(-(c + 1) * h / mu));
        }
        worst = std::max(
            worst,
            std::abs(run.moments.incident_radiation[static_cast<std::size_t>(c)] - exact) / exact);
      }
      errors.push_back(worst);
    }
    const double expected = std::string(scheme) == "step" ? 1.0 : 2.0;
    for (std::size_t k = 1; k < errors.size(); ++k) {
      const double order = std::log2(errors[k - 1] / errors[k]);
      std::printf("%s: %d cells, max relative error %.3e, observed order %.3f\n", scheme, 20 << k,
                  errors[k], order);
      EXPECT_NEAR(order, expected, 0.15) << scheme << " at " << (20 << k) << " cells";
    }
  }
}

TEST(Thermal, BinsThatMissTheEmissionAreReported) {
  // T = 1000 in natural units emits around nu ~ 2800; the default bin 0.5 to 1.5 holds
  // ~1e-10 of it. The run works but says so; bins around k T / h say nothing.
  const std::string deck =
      "[grid]\ncells = [4]\nlower = [0.0]\nupper = [1.0]\n[angles]\nn_mu = 2\nn_phi = 2\n"
      "[[region]]\nsigma_a = 1.0\ntemperature = \"1000 + 10*x\"\n";
  const Simulation missed(io::read_deck(ordinate::testing::write_temp_deck(deck)), 1);
  ASSERT_EQ(missed.warnings().size(), 2u);  // coldest and hottest cell
  EXPECT_NE(missed.warnings()[0].find("of the black-body emission at T = 1001.25"),
            std::string::npos)
      << missed.warnings()[0];
  const Simulation held(io::read_deck(ordinate::testing::write_temp_deck(
                            deck + "[frequency]\nmin = 50\nmax = 20000\nbins = 4\n")),
                        1);
  EXPECT_TRUE(held.warnings().empty());
}

TEST(Thermal, RadiativeSourceIsMinusTheDivergenceOfTheFlux) {
  // The heat source sigma_a G - 4 pi S against -dF/dx from the flux itself (central
  // differences of the cell averages, second order with diamond) in a slab whose
  // temperature varies, and its volume integral against the net inflow through the faces.
  const auto run = ordinate::testing::run_deck_text(R"(
[grid]
cells = [400]
lower = [0.0]
upper = [2.0]
[angles]
n_mu = 8
n_phi = 4
polar_axis = "x"
[frequency]
min = 0.1
max = 20.0
bins = 4
spacing = "log"
[[region]]
sigma_a = "0.5 + 0.3 * nu"
sigma_s = 0.4
temperature = "1 + 0.5 * x"
[boundary]
xmin = { temperature = 2.0 }
[solver]
scheme = "diamond"
tolerance = 1e-12
)");
  ASSERT_TRUE(run.result.converged) << run.result.diagnosis;
  const auto& q = run.moments.radiative_source;
  const auto& f = run.moments.irradiance;
  ASSERT_EQ(q.size(), 400u);
  const double h = 2.0 / 400;
  double largest = 0.0, worst = 0.0, integral = 0.0;
  for (double v : q) largest = std::max(largest, std::abs(v));
  for (std::size_t c = 1; c + 1 < q.size(); ++c)
    worst = std::max(worst, std::abs(-(f[3 * (c + 1)] - f[3 * (c - 1)]) / (2 * h) - q[c]));
  for (double v : q) integral += v * h;
  EXPECT_LT(worst / largest, 2e-3);
  const double net_in = run.balance.inflow[0] + run.balance.inflow[1] - run.balance.outflow[0] -
                        run.balance.outflow[1];
  EXPECT_NEAR(integral, net_in, 1e-9 * std::abs(largest));
  EXPECT_GT(largest, 0.1);  // the test sees a real source
}
