// Hard cases that must stay stable: finite values, no negative density from the positive
// scheme (diamond: negatives repaired and counted), balance closed to the tolerance, and
// an iteration that converges within its bound or stops with a diagnosis.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "tests/support/deck_runner.hpp"

using namespace ordinate;
using ordinate::testing::run_deck;
using ordinate::testing::run_deck_text;

namespace {
constexpr double kPi = std::numbers::pi;

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

void expect_finite_and_non_negative(const ordinate::testing::DeckRun& run) {
  for (double g : run.moments.incident_radiation) {
    ASSERT_TRUE(std::isfinite(g));
    ASSERT_GE(g, 0.0);
  }
}

const std::string kThick =
    ordinate::testing::source_path("tests/stability/thick_diffusive_3d.toml");

TEST(Stability, ThickDiffusiveBoxConvergesInTensOfGmresIterations) {
  for (const char* scheme : {"diamond", "step"}) {
    const auto run = run_deck(kThick, {std::string("solver.scheme=") + scheme});
    ASSERT_TRUE(run.result.converged) << scheme << ": " << run.result.diagnosis;
    EXPECT_LE(run.result.iterations, 60) << scheme;
    EXPECT_LT(run.result.spectral_radius, 0.7) << scheme;
    EXPECT_LT(std::abs(run.balance.relative_imbalance()), 1e-7) << scheme;
    expect_finite_and_non_negative(run);
    std::printf("%s: GMRES + DSA %d iterations, rate %.3f per iteration\n", scheme,
                run.result.iterations, run.result.spectral_radius);
  }
}

TEST(Stability, SourceIterationAloneStopsWithItsSpectralRadius) {
  const auto run = run_deck(kThick, {"solver.acceleration=none", "solver.max_iterations=150"});
  EXPECT_FALSE(run.result.converged);
  EXPECT_GT(run.result.spectral_radius, 0.98);
  EXPECT_NE(run.result.diagnosis.find("more iterations would be needed"), std::string::npos)
      << run.result.diagnosis;
}

TEST(Stability, DsaWithLaggedPeriodicFacesIsDiagnosedAndGmresConverges) {
  // Thin cells, c = 0.9999, periodic: SI + DSA diverges because the periodic inflow is
  // lagged a pass and the diffusion correction does not see it; the diagnosis says so, and
  // GMRES (the faces are among its unknowns) converges.
  const std::string deck = R"deck(
[grid]
cells = [64]
lower = [0.0]
upper = [0.64]
[angles]
n_mu = 8
n_phi = 4
polar_axis = "x"
[[region]]
sigma_a = 1e-4
sigma_s = 0.9999
source = "1 + sin(9.8175 * x)"
[boundary]
xmin = "periodic"
xmax = "periodic"
[solver]
acceleration = "dsa"
tolerance = 1e-8
max_iterations = 60
)deck";
  const auto dsa = ordinate::testing::run_deck_text(deck);
  EXPECT_FALSE(dsa.result.converged);
  EXPECT_NE(dsa.result.diagnosis.find("lagged a pass at the periodic faces"), std::string::npos)
      << dsa.result.diagnosis;
  const auto gmres = ordinate::testing::run_deck_text(
      deck, {"solver.acceleration=gmres", "solver.max_iterations=400"});
  EXPECT_TRUE(gmres.result.converged) << gmres.result.diagnosis;
}

TEST(Stability, DiamondThroughAGradedIndexVoidStaysFinite) {
  // The Luneburg lens with diamond: after GMRES the lagged angular inflow of some lanes is
  // negative, and the repair zeroed every outflow of a void cell (nothing removes
  // photons there), leaving 0 / 0; the step closure now takes over in that case.
  const auto run =
      run_deck(ordinate::testing::source_path("examples/benchmarks/luneburg_lens.toml"),
               {"solver.scheme=diamond"});
  ASSERT_TRUE(run.result.converged) << run.result.diagnosis;
  for (double g : run.moments.incident_radiation) ASSERT_TRUE(std::isfinite(g));
  EXPECT_LT(std::abs(run.balance.relative_imbalance()), 1e-6);
}

TEST(Stability, AllMethodsAgreeWhereEachConverges) {
  const std::string reed = ordinate::testing::source_path("examples/benchmarks/reed.toml");
  const auto si = run_deck(reed, {"solver.acceleration=none"});
  for (const char* acc : {"dsa", "gmres"}) {
    const auto run = run_deck(reed, {std::string("solver.acceleration=") + acc});
    ASSERT_TRUE(run.result.converged) << acc;
    EXPECT_LT(run.result.iterations, si.result.iterations / 4) << acc;
    for (std::size_t c = 0; c < si.moments.cells; ++c)
      ASSERT_NEAR(run.moments.incident_radiation[c], si.moments.incident_radiation[c],
                  1e-8 * si.moments.incident_radiation[c] + 1e-12)
          << acc << " cell " << c;
  }
}

TEST(Stability, OpticallyThickCellsStayPositiveAndBalanced) {
  // sigma_t dx = 1e4 with a beam and a source: step positive, diamond repaired.
  const std::string deck = R"(
[grid]
cells = [20]
lower = [0]
upper = [2]
[angles]
n_mu = 8
n_phi = 4
polar_axis = "x"
[[region]]
sigma_a = 1e5
sigma_s = 1e3
source = 1.0
[boundary]
xmin = { beam = { direction = [1, 0, 0], flux = 1e6 } }
)";
  for (const char* scheme : {"step", "diamond"}) {
    const auto run = run_deck_text(deck, {std::string("solver.scheme=") + scheme});
    ASSERT_TRUE(run.result.converged) << run.result.diagnosis;
    expect_finite_and_non_negative(run);
    EXPECT_LT(std::abs(run.balance.relative_imbalance()), 1e-8) << scheme;
    // Deep inside: G = 4 pi Q / sigma_a (thick diffusion limit of an infinite medium).
    // Diamond's boundary oscillation decays only as (1 - 4 mu / (sigma h))^n per cell, so
    // ten cells from the beam it still shows at the 1e-5 level; step has no such mode.
    const double tolerance = std::string(scheme) == "step" ? 1e-9 : 1e-4;
    EXPECT_NEAR(run.moments.incident_radiation[10] / (4 * kPi * 1.0 / 1e5), 1.0, tolerance)
        << scheme;
    if (std::string(scheme) == "diamond") {
      EXPECT_GT(run.result.negative_fixups, 0u);
    }
  }
}

TEST(Stability, NearlyConservativeClosedBoxReachesItsInfiniteMediumValue) {
  // Scattering ratio 0.9999 with reflective walls: G = 4 pi Q / sigma_a = 4 pi 1e4.
  const auto run = run_deck_text(R"(
[grid]
cells = [6, 6]
lower = [0, 0]
upper = [30, 30]
[angles]
n_mu = 4
n_phi = 8
[[region]]
sigma_a = 1e-4
sigma_s = 0.9999
source = 1.0
[boundary]
xmin = "reflective"
xmax = "reflective"
ymin = "reflective"
ymax = "reflective"
[solver]
tolerance = 1e-10
max_iterations = 300
)");
  ASSERT_TRUE(run.result.converged) << run.result.diagnosis;
  EXPECT_LE(run.result.iterations, 100);
  for (double g : run.moments.incident_radiation) EXPECT_NEAR(g / (4 * kPi * 1e4), 1.0, 1e-7);
}

TEST(Stability, VoidBesideThickAbsorberCastsAPositiveShadow) {
  const auto run = run_deck_text(R"(
[grid]
cells = [40, 40]
lower = [0, 0]
upper = [4, 4]
[angles]
n_mu = 4
n_phi = 16
[[region]]
sigma_a = 0.0
[[region]]
shape = "box"
lower = [1.5, 1.5]
upper = [2.5, 2.5]
sigma_a = 200.0
sigma_s = 50.0
[boundary]
xmin = { isotropic = 1.0 }
[solver]
scheme = "diamond"
)");
  ASSERT_TRUE(run.result.converged) << run.result.diagnosis;
  expect_finite_and_non_negative(run);
  EXPECT_LT(std::abs(run.balance.relative_imbalance()), 1e-8);
  const auto& grid = run.sim->grid();
  const double lit = run.moments.incident_radiation[grid.index(5, 20, 0)];
  const double shadow = run.moments.incident_radiation[grid.index(27, 20, 0)];
  EXPECT_LT(shadow, lit);  // behind the absorber
  EXPECT_GT(shadow, 0.0);  // but lit from the side through the void
}

TEST(Stability, GrazingBeamIsCarriedWithoutLoss) {
  // A beam almost parallel to its face (and near the polar axis z) rides the most
  // grazing incoming ordinate, next to the pole.
  const auto run = run_deck_text(R"(
[grid]
cells = [200]
lower = [0]
upper = [0.05]
[angles]
n_mu = 16
n_phi = 32
[[region]]
sigma_a = 1.0
[boundary]
xmin = { beam = { direction = [0.02, 0.0, 0.9998], flux = 1.0 } }
[solver]
scheme = "diamond"
first_collision = "off"  # the ordinates' own beam (traced, it is exact: analytic_test)
)");
  const double mu_x = ordinate::testing::beam_carrier(run, 0).x;
  EXPECT_LT(mu_x, 0.15);
  expect_finite_and_non_negative(run);
  EXPECT_NEAR(run.balance.inflow[0], 1.0, 1e-12);
  EXPECT_NEAR(run.balance.outflow[1], std::exp(-0.05 / mu_x), 1e-4);
  EXPECT_LT(std::abs(run.balance.relative_imbalance()), 1e-12);
}

TEST(Stability, DynamicRangeFrom1eMinus30To1e30) {
  // The equations are linear in the source and scale with 1/sigma: neither extreme may
  // overflow or flush the answer to zero.
  const std::string deck = R"(
[grid]
cells = [30]
lower = [0]
upper = [3]
[angles]
n_mu = 4
n_phi = 4
polar_axis = "x"
[[region]]
sigma_a = 1.0
sigma_s = 0.5
source = 1.0
)";
  const auto base = run_deck_text(deck);
  for (const char* scale : {"1e-30", "1e30"}) {
    std::string scaled = deck;
    scaled.replace(scaled.find("source = 1.0"), 12, std::string("source = ") + scale);
    const auto run = run_deck_text(scaled);
    ASSERT_TRUE(run.result.converged);
    const double factor = std::stod(scale);
    for (std::size_t c = 0; c < base.moments.cells; ++c)
      EXPECT_NEAR(run.moments.incident_radiation[c] / factor, base.moments.incident_radiation[c],
                  1e-10 * base.moments.incident_radiation[c]);
  }
  for (const char* scale :
       {"1e-30", "1e30"}) {  // lengths x s, cross sections / s: same optical depths
    const double s = std::stod(scale);
    std::string scaled = deck;
    scaled.replace(scaled.find("upper = [3]"), 11, "upper = [" + number(3 * s) + "]");
    scaled.replace(scaled.find("sigma_a = 1.0"), 13, "sigma_a = " + number(1.0 / s));
    scaled.replace(scaled.find("sigma_s = 0.5"), 13, "sigma_s = " + number(0.5 / s));
    scaled.replace(scaled.find("source = 1.0"), 12, "source = " + number(1.0 / s));
    const auto run = run_deck_text(scaled);
    ASSERT_TRUE(run.result.converged) << scale;
    for (std::size_t c = 0; c < base.moments.cells; ++c)
      EXPECT_NEAR(run.moments.incident_radiation[c], base.moments.incident_radiation[c],
                  1e-8 * base.moments.incident_radiation[c])
          << scale;
  }
}

}  // namespace

#include "solver/core/time_stepper.hpp"
#include "solver/io/deck_reader.hpp"

namespace {

TEST(Stability, ConservativeScatteringInAClosedBoxHasNoSteadyStateAndSaysSo) {
  // Scattering ratio exactly 1, reflective walls, a source: photons can never leave.
  const auto run = run_deck_text(R"(
[grid]
cells = [4, 4]
lower = [0, 0]
upper = [1, 1]
[angles]
n_mu = 2
n_phi = 4
[[region]]
sigma_s = 1.0
source = 1.0
[boundary]
xmin = "reflective"
xmax = "reflective"
ymin = "reflective"
ymax = "reflective"
)");
  EXPECT_FALSE(run.result.converged);
  EXPECT_EQ(run.result.iterations, 0);  // detected from the scene, not by looping
  EXPECT_NE(run.result.diagnosis.find("no steady state"), std::string::npos);
}

struct RefractiveCase {
  const char* name;
  const char* eta;
  const char* beam;
};

class RefractiveStability : public ::testing::TestWithParam<RefractiveCase> {};

TEST_P(RefractiveStability, BeamsThroughSharpAndSteepIndexChangesStayPositiveAndBalanced) {
  // Both spatial schemes, with the reconstructed (limited, second-order) angular values
  // and with upwind ones: non-negative, finite and balanced to the tolerance.
  const auto c = GetParam();
  for (const char* angular : {"second_order", "upwind"})
    for (const char* scheme : {"step", "diamond"}) {
      const auto run = run_deck_text(std::string(R"(
[grid]
cells = [40, 40]
lower = [0, 0]
upper = [1, 1]
[angles]
n_mu = 8
n_phi = 16
[[region]]
sigma_a = 0.2
sigma_s = 0.3
eta = ")") + c.eta + R"("
[boundary]
xmin = { beam = { direction = )" + c.beam +
                                         R"(, flux = 1.0 } }
[solver]
tolerance = 1e-10
max_iterations = 2000
)",
                                     {std::string("solver.scheme=") + scheme,
                                      std::string("solver.angular_scheme=") + angular});
      ASSERT_TRUE(run.result.converged)
          << c.name << " " << scheme << " " << angular << ": " << run.result.diagnosis;
      EXPECT_EQ(run.sim->refraction()->reconstruction() != nullptr,
                std::string(angular) == "second_order");
      expect_finite_and_non_negative(run);
      EXPECT_LT(std::abs(run.balance.relative_imbalance()), 1e-8)
          << c.name << " " << scheme << " " << angular;
      EXPECT_LT(run.sim->refraction()->conservation_defect(), 1e-12);
    }
}

INSTANTIATE_TEST_SUITE_P(
    Cases, RefractiveStability,
    ::testing::Values(
        RefractiveCase{"jump_by_3_across_one_face", "x < 0.5 ? 1 : 3", "[1.0, 0.3, 0.1]"},
        RefractiveCase{"steep_smooth_gradient", "2 + tanh(40 * (x - 0.5))", "[1.0, 0.3, 0.1]"},
        // A beam near the polar axis z, where phi-dot ~ 1 / sin(theta) is stiffest.
        RefractiveCase{"polar_cap_stiffness", "1 + 2 * y", "[0.1, 0.0, 0.995]"}),
    [](const auto& param_info) { return std::string(param_info.param.name); });

TEST(Stability, FastTimeRefractionAcrossManyBinsPerStepAndOutOfRange) {
  // eta rises 1 -> 21 in ten steps: photons shift across many bins per step and out of
  // the lowest edge. Everything stays finite and positive; photons are conserved up to
  // the tallied leakage.
  Simulation sim(io::read_deck(ordinate::testing::write_temp_deck(R"TOML(
[problem]
mode = "transient"
[grid]
cells = [1]
lower = [0.0]
upper = [1.0]
[angles]
n_mu = 2
n_phi = 4
[frequency]
min = 0.1
max = 10.0
bins = 30
spacing = "log"
[[region]]
eta = "1 + 20 * t"
[boundary]
xmin = "reflective"
xmax = "reflective"
[time]
end = 1.0
step = 0.1
initial = "2 * nu^3 / (exp(nu) - 1)"
[solver]
tolerance = 1e-12
max_iterations = 5000

)TOML")),
                 2);
  TimeStepper stepper(sim);
  double photons = sim.moments(stepper.initial_moments()).photon_density[0];
  stepper.run([&](const StepReport& r) {
    ASSERT_TRUE(r.result.converged) << r.result.diagnosis;
    const MomentFields m = sim.moments(r.result.moments);
    for (double g : m.bin_incident_radiation) {
      ASSERT_TRUE(std::isfinite(g));
      ASSERT_GE(g, 0.0);
    }
    const double leak = stepper.step_length() * r.balance.frequency_leakage / sim.bins().center(0);
    EXPECT_NEAR(m.photon_density[0], photons - leak, 1e-10 * photons);
    photons = m.photon_density[0];
    EXPECT_LT(std::abs(r.balance.relative_imbalance()), 1e-10);
  });
  EXPECT_GT(photons, 0.0);
}

TEST(Stability, ImplicitStepsOneHundredTimesTheCourantLimit) {
  // Scattering slab, dt = 100 h / c, a source switched on at t = 0: positive at every
  // step, balanced, converging to the steady answer 4 pi Q / sigma_a in the interior.
  Simulation sim(io::read_deck(ordinate::testing::write_temp_deck(R"TOML(
[problem]
mode = "transient"
[grid]
cells = [40]
lower = [0.0]
upper = [4.0]
[angles]
n_mu = 8
n_phi = 4
polar_axis = "x"
[[region]]
sigma_a = 1.0
sigma_s = 5.0
source = 1.0
[boundary]
xmin = "reflective"
xmax = "reflective"
[time]
end = 200.0
cfl = 100.0
scheme = "backward_euler"
[solver]
scheme = "diamond"
tolerance = 1e-11

)TOML")),
                 2);
  TimeStepper stepper(sim);
  EXPECT_EQ(stepper.step_count(), 20);
  std::vector<double> last;
  stepper.run([&](const StepReport& r) {
    ASSERT_TRUE(r.result.converged) << r.result.diagnosis;
    for (std::size_t c = 0; c < sim.grid().cell_count(); ++c) {
      ASSERT_TRUE(std::isfinite(r.result.moments[c * kOutputMoments]));
      ASSERT_GE(r.result.moments[c * kOutputMoments], 0.0);
    }
    EXPECT_LT(std::abs(r.balance.relative_imbalance()), 1e-9);
    last = r.result.moments;
  });
  EXPECT_NEAR(last[20 * kOutputMoments] / (4 * kPi), 1.0, 1e-8);
}

}  // namespace
