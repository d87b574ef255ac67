// Manufactured solutions for streaming + absorption + scattering in 1D, 2D and 3D: the
// observed order of the step scheme is about 1 and of diamond about 2.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include "tests/support/deck_runner.hpp"

using namespace ordinate;

namespace {

/// G = 4 pi A of each deck's manufactured solution at a point.
double periodic_exact(const glm::dvec3& p, int) {
  return 4.0 * std::numbers::pi * (1.0 + 0.5 * std::sin(2.0 * std::numbers::pi * p.x));
}
double bump_exact(const glm::dvec3& p, int dimension) {
  double bump = 0.5;
  for (int d = 0; d < dimension; ++d) bump *= std::pow(std::sin(std::numbers::pi * p[d]), 2);
  return 4.0 * std::numbers::pi * (1.0 + bump);
}

struct MmsCase {
  std::string deck;
  double (*exact)(const glm::dvec3&, int);
  int dimension;
  std::size_t coarse;  // cells per axis of the coarsest grid; then 2x and 4x
  std::string scheme;
  double min_order, max_order;
};

std::string cells_override(int dimension, std::size_t n) {
  std::string s = "grid.cells=[";
  for (int a = 0; a < dimension; ++a) s += (a ? ", " : "") + std::to_string(n);
  return s + "]";
}

/// Relative RMS error of G against the exact value at the cell centres.
double relative_error(const ordinate::testing::DeckRun& run,
                      double (*exact_g)(const glm::dvec3&, int)) {
  const auto& grid = run.sim->grid();
  double e2 = 0.0, n2 = 0.0;
  for (std::size_t k = 0; k < grid.cells(2); ++k)
    for (std::size_t j = 0; j < grid.cells(1); ++j)
      for (std::size_t i = 0; i < grid.cells(0); ++i) {
        const auto p = grid.cell_center(i, j, k);
        const double exact = exact_g(p, grid.dimension());
        const double g = run.moments.incident_radiation[grid.index(i, j, k)];
        e2 += (g - exact) * (g - exact);
        n2 += exact * exact;
      }
  return std::sqrt(e2 / n2);
}

class ManufacturedSolution : public ::testing::TestWithParam<MmsCase> {};

TEST_P(ManufacturedSolution, ObservedOrderMatchesTheScheme) {
  const MmsCase& c = GetParam();
  double errors[3];
  for (int level = 0; level < 3; ++level) {
    const auto run = ordinate::testing::run_deck(
        ordinate::testing::source_path("tests/mms/" + c.deck),
        {cells_override(c.dimension, c.coarse << level), "solver.scheme=\"" + c.scheme + "\""});
    ASSERT_TRUE(run.result.converged) << run.result.diagnosis;
    EXPECT_LT(std::abs(run.balance.relative_imbalance()), 1e-10);
    errors[level] = relative_error(run, c.exact);
  }
  const double order = std::log2(errors[1] / errors[2]);
  RecordProperty("observed_order", std::to_string(order));
  std::printf("%s %s: errors %.3e %.3e %.3e, observed order %.3f\n", c.deck.c_str(),
              c.scheme.c_str(), errors[0], errors[1], errors[2], order);
  EXPECT_GT(order, c.min_order);
  EXPECT_LT(order, c.max_order);
  EXPECT_LT(errors[2], errors[1]);
  EXPECT_LT(errors[1], errors[0]);
}

INSTANTIATE_TEST_SUITE_P(
    StreamingAbsorptionScattering, ManufacturedSolution,
    ::testing::Values(MmsCase{"mms_1d.toml", periodic_exact, 1, 40, "step", 0.85, 1.15},
                      MmsCase{"mms_1d.toml", periodic_exact, 1, 40, "diamond", 1.85, 2.15},
                      MmsCase{"mms_2d.toml", bump_exact, 2, 16, "step", 0.8, 1.2},
                      MmsCase{"mms_2d.toml", bump_exact, 2, 16, "diamond", 1.8, 2.2},
                      MmsCase{"mms_3d.toml", bump_exact, 3, 8, "step", 0.75, 1.25},
                      MmsCase{"mms_3d.toml", bump_exact, 3, 8, "diamond", 1.75, 2.25}),
    [](const auto& param_info) {
      return param_info.param.deck.substr(0, param_info.param.deck.find(".")) + "_" +
             param_info.param.scheme;
    });

}  // namespace

namespace {

// The angular redistribution term alone in angle: a fine diamond mesh keeps the spatial
// error far below the angular one, so refining n_mu measures the fluxes between (mu, phi)
// cells: first order for the upwind values, second for the reconstructed ones.
double slab_refraction_error(int n_mu, const std::string& angular_scheme) {
  const auto run = ordinate::testing::run_deck(
      ordinate::testing::source_path("tests/mms/mms_refraction_1d.toml"),
      {"angles.n_mu=" + std::to_string(n_mu), "grid.cells=[2000]",
       "solver.angular_scheme=" + angular_scheme});
  EXPECT_TRUE(run.result.converged) << run.result.diagnosis;
  EXPECT_NE(run.sim->refraction(), nullptr);
  const auto& grid = run.sim->grid();
  double e = 0.0;
  for (std::size_t i = grid.cells(0) / 10; i < grid.cells(0) - grid.cells(0) / 10; ++i) {
    const double x = grid.cell_center(i, 0, 0).x,
                 exact = 4.0 * std::numbers::pi * std::sin(std::numbers::pi * x);
    e = std::max(e, std::abs(run.moments.incident_radiation[i] / exact - 1.0));
  }
  return e;
}

/// The slab's observed order between n_mu = 16 and 32 (errors at 8, 16, 32 printed).
double slab_refraction_order(const std::string& angular_scheme) {
  const double e[3] = {slab_refraction_error(8, angular_scheme),
                       slab_refraction_error(16, angular_scheme),
                       slab_refraction_error(32, angular_scheme)};
  const double order = std::log2(e[1] / e[2]);
  std::printf("refraction angular term, %s: errors %.3e %.3e %.3e, order %.3f\n",
              angular_scheme.c_str(), e[0], e[1], e[2], order);
  return order;
}

TEST(ManufacturedRefraction, UpwindAngularTermIsFirstOrderInAngle) {
  const double order = slab_refraction_order("upwind");
  EXPECT_GT(order, 0.85);
  EXPECT_LT(order, 1.15);
}

TEST(ManufacturedRefraction, ReconstructedAngularTermIsSecondOrderInAngle) {
  EXPECT_GT(slab_refraction_order("second_order"), 1.8);  // measured 2.9: L is linear in mu here
}

// tests/mms/mms_refraction_sphere.toml: an angular part exp(a . w) that varies over the
// whole sphere, so mu and phi faces, the poles and the cell around -grad eta all carry
// the solution. G's largest relative error over the inner 80 % of the slab.
double sphere_refraction_error(int n_mu, int n_phi, int cells, const std::string& angular_scheme) {
  const auto run = ordinate::testing::run_deck(
      ordinate::testing::source_path("tests/mms/mms_refraction_sphere.toml"),
      {"angles.n_mu=" + std::to_string(n_mu), "angles.n_phi=" + std::to_string(n_phi),
       "grid.cells=[" + std::to_string(cells) + "]", "solver.angular_scheme=" + angular_scheme});
  EXPECT_TRUE(run.result.converged) << run.result.diagnosis;
  const double a = std::sqrt(0.8 * 0.8 + 0.4 * 0.4 + 0.3 * 0.3), mean = std::sinh(a) / a;
  const auto& grid = run.sim->grid();
  double e = 0.0;
  for (std::size_t i = grid.cells(0) / 10; i < grid.cells(0) - grid.cells(0) / 10; ++i) {
    const double x = grid.cell_center(i, 0, 0).x;
    const double exact = 4.0 * std::numbers::pi * std::sin(std::numbers::pi * x) * mean;
    e = std::max(e, std::abs(run.moments.incident_radiation[i] / exact - 1.0));
  }
  return e;
}

TEST(ManufacturedRefraction, SmoothOverTheSphereConvergesAtSecondOrderInAngle) {
  // Space fixed and fine (diamond, 1000 cells: spatial error ~1e-7), n_mu x n_phi doubled.
  double e[2][3];
  const char* schemes[2] = {"upwind", "second_order"};
  for (int s = 0; s < 2; ++s)
    for (int level = 0; level < 3; ++level)
      e[s][level] = sphere_refraction_error(4 << level, 8 << level, 1000, schemes[s]);
  const double upwind = std::log2(e[0][1] / e[0][2]), second = std::log2(e[1][1] / e[1][2]);
  std::printf(
      "sphere MMS in angle: upwind %.3e %.3e %.3e (order %.3f); second order %.3e %.3e %.3e (order "
      "%.3f)\n",
      e[0][0], e[0][1], e[0][2], upwind, e[1][0], e[1][1], e[1][2], second);
  EXPECT_LT(upwind, 1.3);  // a wrong (first-order) scheme fails the bound below
  EXPECT_GT(second, 1.8);
  EXPECT_LT(e[1][2], 0.25 * e[0][2]);
}

TEST(ManufacturedRefraction, SmoothOverTheSphereConvergesAtSecondOrderInSpaceAndAngleTogether) {
  // Diamond in space, cells and n_mu x n_phi doubled together.
  double e[3];
  for (int level = 0; level < 3; ++level)
    e[level] = sphere_refraction_error(4 << level, 8 << level, 50 << level, "second_order");
  const double order = std::log2(e[1] / e[2]);
  std::printf("sphere MMS in space and angle: %.3e %.3e %.3e (order %.3f)\n", e[0], e[1], e[2],
              order);
  EXPECT_GT(order, 1.8);
}

}  // namespace

#include "solver/core/time_stepper.hpp"
#include "solver/io/deck_reader.hpp"

namespace {

// The frequency-shift term alone (tests/mms/mms_frequency_shift.toml): refining the log
// bins at a small BDF2 step measures the first-order upwind fluxes across bin edges.
double frequency_shift_error(std::size_t bins) {
  ordinate::Simulation sim(
      ordinate::io::read_deck(ordinate::testing::source_path("tests/mms/mms_frequency_shift.toml"),
                              {"frequency.bins=" + std::to_string(bins)}),
      2);
  ordinate::TimeStepper stepper(sim);
  std::vector<double> raw;
  double t = 0.0;
  stepper.run([&](const ordinate::StepReport& r) {
    EXPECT_TRUE(r.result.converged) << r.result.diagnosis;
    raw = r.result.moments;
    t = r.time;
  });
  const ordinate::MomentFields m = sim.moments(raw);
  const auto& b = sim.bins();
  const double s = std::exp(0.5 * t), sigma = 0.3;
  auto cumulative = [&](double u) {
    return sigma * std::sqrt(std::numbers::pi / 2.0) *
           std::erf(std::log(u) / (sigma * std::sqrt(2.0)));
  };
  double error = 0.0, total = 0.0;
  for (std::size_t g = 0; g < b.count(); ++g) {
    // Photons per unit solid angle in bin g: G_g / (4 pi h nu_g v), v = c / eta.
    const double photons = m.bin_incident_radiation[g] * sim.materials().eta[g] /
                           (4.0 * std::numbers::pi * b.center(g));
    const double exact = cumulative(b.edges[g + 1] * s) - cumulative(b.edges[g] * s);
    error += std::abs(photons - exact);
    total += exact;
  }
  return error / total;
}

TEST(ManufacturedFrequencyShift, FrequencyTermIsFirstOrderInBins) {
  const double e1 = frequency_shift_error(40), e2 = frequency_shift_error(80),
               e3 = frequency_shift_error(160);
  const double order = std::log2(e2 / e3);
  std::printf("frequency shift: errors %.3e %.3e %.3e, order %.3f\n", e1, e2, e3, order);
  EXPECT_LT(e3, e2);
  EXPECT_LT(e2, e1);
  EXPECT_GT(order, 0.8);
  EXPECT_LT(order, 1.3);
}

}  // namespace
