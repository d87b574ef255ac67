// Refraction by a graded index: the well-balanced equilibrium L = eta^2 B, photon
// conservation of the angular fluxes, the hot-wall slab's critical angle, and constant
// eta costing nothing.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "solver/problem/planck.hpp"
#include "tests/support/deck_runner.hpp"

using namespace ordinate;
using ordinate::testing::run_deck_text;

namespace {
constexpr double kPi = std::numbers::pi;

std::string box(int d, const std::string& walls_value, double size = 1.0) {
  std::string cells = "[", lower = "[", upper = "[", walls;
  const int n[3] = {24, 10, 6};
  for (int a = 0; a < d; ++a) {
    cells += std::string(a ? ", " : "") + std::to_string(n[d - 1]);
    lower += std::string(a ? ", " : "") + "0.0";
    upper += std::string(a ? ", " : "") + std::to_string(size);
    const std::string axis(1, "xyz"[a]);
    walls += axis + "min = " + walls_value + "\n" + axis + "max = " + walls_value + "\n";
  }
  return "[grid]\ncells = " + cells + "]\nlower = " + lower + "]\nupper = " + upper +
         "]\n[boundary]\n" + walls;
}

struct Profile {
  const char* name;
  const char* eta;
};

class IsothermalGradedIndex : public ::testing::TestWithParam<std::tuple<int, Profile>> {};

TEST_P(IsothermalGradedIndex, KeepsEtaSquaredPlanckToRoundOff) {
  const auto [d, profile] = GetParam();
  const auto run = run_deck_text(box(d, "{ temperature = 1.0 }") + R"(
[angles]
inflow_flux = "quadrature"  # the wall radiance as it is: an exact discrete equilibrium
n_mu = 4
n_phi = 8
[[region]]
sigma_a = "0.3 + x"
sigma_s = 0.4
temperature = 1.0
eta = ")" + std::string(profile.eta) +
                                 R"("
[solver]
scheme = "diamond"
tolerance = 1e-13
max_iterations = 400
)");
  ASSERT_TRUE(run.result.converged) << run.result.diagnosis;
  ASSERT_NE(run.sim->refraction(), nullptr);
  EXPECT_LT(run.sim->refraction()->conservation_defect(), 1e-12);
  const double b = planck_bin(0.5, 1.5, 1.0, Units::natural);
  const auto& eta = run.sim->materials().eta;
  for (std::size_t c = 0; c < run.moments.cells; ++c)
    ASSERT_NEAR(run.moments.incident_radiation[c] / (4 * kPi * eta[c] * eta[c] * b), 1.0, 1e-10)
        << profile.name << " cell " << c;
  EXPECT_LT(std::abs(run.balance.relative_imbalance()), 1e-10);
}

INSTANTIATE_TEST_SUITE_P(
    Profiles, IsothermalGradedIndex,
    ::testing::Combine(::testing::Values(1, 2, 3),
                       ::testing::Values(Profile{"linear", "1 + 2 * x"},
                                         Profile{"sinusoidal",
                                                 "1.5 + 0.4 * sin(6.28 * x) * cos(3 * y)"},
                                         Profile{"jump", "x < 0.5 ? 1 : 3"})),
    [](const auto& param_info) {
      return std::to_string(std::get<0>(param_info.param)) + "D_" +
             std::get<1>(param_info.param).name;
    });

class WallInGradedIndex : public ::testing::TestWithParam<int> {};

// Walls bounding a graded index see the index at the wall itself: with eta = 1.2 + 0.6 x
// on [0, 1], isotropic walls of radiance eta(0)^2 = 1.44 and eta(1)^2 = 3.24 and emission
// eta^2 (sigma_a = 1) are in equilibrium, L = eta^2 in every cell, with no net flux (with
// the first cell's eta at the wall this was off by 1.3e-3). Other axes are reflective.
TEST_P(WallInGradedIndex, IsotropicWallsOfEtaWallSquaredLeaveTheEquilibriumUndisturbed) {
  const int d = GetParam();
  std::string cells = "[", lower = "[", upper = "[",
              walls = "xmin = { isotropic = 1.44 }\nxmax = { isotropic = 3.24 }\n";
  const int n[3] = {20, 6, 4};
  for (int a = 0; a < d; ++a) {
    cells += std::string(a ? ", " : "") + std::to_string(n[a]);
    lower += std::string(a ? ", " : "") + "0.0";
    upper += std::string(a ? ", " : "") + "1.0";
    if (a > 0)
      walls += std::string(1, "xyz"[a]) + "min = \"reflective\"\n" + std::string(1, "xyz"[a]) +
               "max = \"reflective\"\n";
  }
  for (const char* scheme : {"step", "diamond"}) {
    const auto run = run_deck_text("[grid]\ncells = " + cells + "]\nlower = " + lower +
                                   "]\nupper = " + upper + "]\n[boundary]\n" + walls + R"(
[angles]
inflow_flux = "quadrature"  # the wall radiance as it is: an exact discrete equilibrium
n_mu = 6
n_phi = 8
[[region]]
sigma_a = 1.0
eta = "1.2 + 0.6 * x"
source = "(1.2 + 0.6 * x)^2"
[solver]
tolerance = 1e-13
max_iterations = 500
scheme = ")" + std::string(scheme) +
                                   "\"\n");
    ASSERT_TRUE(run.result.converged) << run.result.diagnosis;
    ASSERT_NE(run.sim->refraction(), nullptr);
    const auto& eta = run.sim->materials().eta;
    double worst = 0.0, flux = 0.0;
    for (std::size_t c = 0; c < run.moments.cells; ++c) {
      worst = std::max(
          worst, std::abs(run.moments.incident_radiation[c] / (4 * kPi * eta[c] * eta[c]) - 1.0));
      flux = std::max(flux,
                      std::abs(run.moments.irradiance[3 * c]) / run.moments.incident_radiation[c]);
    }
    EXPECT_LT(worst, 1e-9) << d << "D " << scheme;
    EXPECT_LT(flux, 1e-9) << d << "D " << scheme << ": net flux";
  }
}

INSTANTIATE_TEST_SUITE_P(Dimensions, WallInGradedIndex, ::testing::Values(1, 2, 3),
                         [](const auto& p) { return std::to_string(p.param) + "D"; });

class HotWallSlab : public ::testing::TestWithParam<const char*> {};

TEST_P(HotWallSlab, HasNoReturningPhotonsAndGApproachesTheCriticalAngleLaw) {
  // Transparent slab, eta = 1 + x, black wall at T on x = 0, cold far side: L = eta^2 B
  // for mu > mu_c = sqrt(1 - (eta0/eta)^2), zero below; net flux pi eta0^2 B everywhere.
  // The jump at mu_c is a discontinuity in angle: both angular schemes converge at first
  // order there, the reconstructed one from a smaller error.
  const double b = planck_bin(0.5, 1.5, 1.0, Units::natural);
  const std::string scheme = GetParam();
  double previous = 1.0;
  std::vector<double> errors;
  for (int n_mu : {16, 32, 64}) {
    const auto run =
        run_deck_text(R"(
[grid]
cells = [100]
lower = [0.0]
upper = [1.0]
[angles]
n_phi = 4
polar_axis = "x"
[[region]]
eta = "1 + x"
[boundary]
xmin = { temperature = 1.0 }
[solver]
tolerance = 1e-12
max_iterations = 500
[output]
probes = [[0.505]]
)",
                      {"angles.n_mu=" + std::to_string(n_mu), "solver.angular_scheme=" + scheme});
    ASSERT_TRUE(run.result.converged) << run.result.diagnosis;
    double current = std::numbers::pi * b;  // the wall's normalized flux pi eta0^2 B
    const double eta_wall = run.sim->materials().wall_eta[0][0];  // the index at x = 0 itself
    EXPECT_DOUBLE_EQ(eta_wall, 1.0);
    current *= eta_wall * eta_wall;
    EXPECT_NEAR(run.balance.inflow[0], current, 1e-13 * current);
    EXPECT_LT(run.balance.outflow[0], 1e-14 * current);             // nothing comes back
    EXPECT_NEAR(run.balance.outflow[1], current, 1e-12 * current);  // all of it crosses the slab
    const double eta = 1.505, mu_c = std::sqrt(1.0 - 1.0 / (eta * eta));
    const auto& grid = run.sim->grid();
    const std::size_t c = grid.locate({0.505, 0, 0}).value()[0];
    const double g_exact = 2 * kPi * eta * eta * b * (1 - mu_c);
    const double error = std::abs(run.moments.incident_radiation[c] / g_exact - 1.0);
    errors.push_back(error);
    std::printf("%s, n_mu %d: G error %.3e\n", scheme.c_str(), n_mu, error);
    previous = error;
  }
  // At first order in angle across the critical-angle jump (halving per refinement, give or
  // take the jump's place in its cell).
  EXPECT_LT(errors[2], 0.6 * errors[0]);
  EXPECT_LT(previous, 0.03);
}

INSTANTIATE_TEST_SUITE_P(AngularSchemes, HotWallSlab, ::testing::Values("upwind", "second_order"));

TEST(Refraction, ConstantIndexRunsTheStraightRayKernelAndScalesTheEnergyDensity) {
  const std::string deck = R"(
[grid]
cells = [30]
lower = [0.0]
upper = [1.0]
[[region]]
sigma_a = 1.0
source = 1.0
)";
  const auto plain = run_deck_text(deck);
  const auto dense = run_deck_text(deck + "eta = 2.0\n");
  EXPECT_EQ(dense.sim->refraction(), nullptr);
  EXPECT_EQ(dense.result.sweeps, plain.result.sweeps);
  EXPECT_EQ(dense.result.iterations, 0);
  for (std::size_t c = 0; c < plain.moments.cells; ++c) {
    EXPECT_DOUBLE_EQ(dense.moments.incident_radiation[c], plain.moments.incident_radiation[c]);
    EXPECT_DOUBLE_EQ(dense.moments.energy_density[c], 2.0 * plain.moments.energy_density[c]);
  }
}

TEST(Refraction, CanBeForcedOffAndSaysSo) {
  const auto run = run_deck_text(R"(
[grid]
cells = [10]
lower = [0.0]
upper = [1.0]
[[region]]
sigma_a = 1.0
eta = "1 + x"
[effects]
refraction = "off"
)");
  EXPECT_EQ(run.sim->refraction(), nullptr);
  bool found = false;
  for (const auto& e : run.sim->effects()) {
    if (e.name != "refraction") continue;
    found = true;
    EXPECT_FALSE(e.on);
    EXPECT_NE(e.reason.find("forced off"), std::string::npos);
  }
  EXPECT_TRUE(found);
}

}  // namespace

namespace {

TEST(Refraction, BeamCentroidFollowsTheRayEquationParabola) {
  // eta^2 = 1 + G y: a ray leaving at angle a to x follows y = y0 + x tan(a) + G x^2 / (4 p^2),
  // with p = eta_eff(y0) cos(a) and eta_eff^2 = eta^2 - (eta w_z)^2 for its ordinate. The
  // beam along x rides the two ordinates at azimuths +-a0 in equal shares (its net flux
  // then points along x), so its centroid follows the mean of their rays: y0 + G x^2 / (4 p^2).
  const auto run =
      ordinate::testing::run_deck(ordinate::testing::source_path("examples/bending_beam.toml"),
                                  {"grid.cells=[80, 80]", "angles.n_phi=32"});
  ASSERT_TRUE(run.result.converged) << run.result.diagnosis;
  const double gradient = 0.3, y0 = 1.0;
  const glm::dvec3 w = ordinate::testing::beam_ordinate(run.sim->quadrature(), {1.0, 0.0, 0.0});
  const double eta2 = 1.0 + gradient * y0, eff2 = eta2 * (1.0 - w.z * w.z);
  const double a0 = std::atan2(w.y, w.x), p2 = eff2 * std::cos(a0) * std::cos(a0);
  const auto& grid = run.sim->grid();
  for (double x : {1.0, 2.0, 3.0}) {
    const std::size_t i = grid.locate({x, 0.5, 0}).value()[0];
    double sum = 0.0, moment = 0.0;
    for (std::size_t j = 0; j < grid.cells(1); ++j) {
      const double g = run.moments.incident_radiation[grid.index(i, j, 0)];
      sum += g;
      moment += g * grid.cell_center(i, j, 0).y;
    }
    const double xc = grid.cell_center(i, 0, 0).x;
    const double expected = y0 + gradient * xc * xc / (4.0 * p2);
    std::printf("x = %.3f: centroid %.4f, ray %.4f\n", xc, moment / sum, expected);
    EXPECT_NEAR(moment / sum, expected, 2.0 * grid.spacing(1)) << "x = " << xc;
    EXPECT_GT(moment / sum - y0, 0.5 * (expected - y0));  // it bends
  }
}

}  // namespace

namespace {

struct Spot {
  double peak_y, half_width, peak_value, expected_y;
};

/// The focal spot on the column through x = 1 (the rim opposite the beam's entry): the
/// peak, and the half width at half maximum around it. A Luneburg lens brings a beam
/// travelling at angle a to the rim point (cos a, sin a). The beam is carried by the
/// ordinates at the two azimuths that bracket (1, 0, 0), +-a, with equal shares (its net
/// flux points along x): two foci near y = +-sin a, about 0.19 apart here (just inside
/// the rim: the polar level's in-plane index), which these grids do not resolve, so the
/// spot is centred on the net direction's rim point, y = 0.
Spot focal_spot(const ordinate::testing::DeckRun& run) {
  const auto& grid = run.sim->grid();
  const std::size_t i = grid.locate({1.0, 0.0, 0}).value()[0];
  std::vector<double> g(grid.cells(1));
  std::size_t top = 0;
  for (std::size_t j = 0; j < g.size(); ++j) {
    g[j] = run.moments.incident_radiation[grid.index(i, j, 0)];
    if (g[j] > g[top]) top = j;
  }
  std::size_t lo = top, hi = top;
  while (lo > 0 && g[lo - 1] > 0.5 * g[top]) --lo;
  while (hi + 1 < g.size() && g[hi + 1] > 0.5 * g[top]) ++hi;
  glm::dvec3 net(0.0);  // the carriers' mean direction (equal shares)
  for (std::size_t d : run.sim->boundaries().beam_ordinates(0))
    net += run.sim->quadrature()[d].omega;
  const double angle = std::atan2(net.y, net.x);
  return {grid.cell_center(i, top, 0).y, 0.5 * static_cast<double>(hi - lo + 1) * grid.spacing(1),
          g[top], std::sin(angle)};
}

/// The beam of examples/bending_beam.toml, eta^2 = 1 + G y: its centroid bends as
/// y0 + kappa x^2 with kappa = G / (4 eta^2(y0)) for a ray leaving along x. The relative
/// curvature errors with n_mu x n_phi = 4 x 16, 8 x 32, 16 x 64.
std::vector<double> beam_curvature_errors(const std::string& angular_scheme) {
  const double gradient = 0.3, y0 = 1.0, exact = gradient / (4.0 * (1.0 + gradient * y0));
  std::vector<double> errors;
  for (int level = 0; level < 3; ++level) {
    const int n_mu = 4 << level, n_phi = 16 << level;
    const auto run = ordinate::testing::run_deck(
        ordinate::testing::source_path("examples/bending_beam.toml"),
        {"grid.cells=[100, 100]", "angles.n_mu=" + std::to_string(n_mu),
         "angles.n_phi=" + std::to_string(n_phi), "solver.angular_scheme=" + angular_scheme});
    EXPECT_TRUE(run.result.converged) << run.result.diagnosis;
    const auto& grid = run.sim->grid();
    double xx = 0.0, xy = 0.0;  // least squares of (centroid - y0) = kappa x^2
    for (std::size_t i = 0; i < grid.cells(0); ++i) {
      const double x = grid.cell_center(i, 0, 0).x;
      if (x < 0.5 || x > 3.0) continue;
      double sum = 0.0, moment = 0.0;
      for (std::size_t j = 0; j < grid.cells(1); ++j) {
        const double g = run.moments.incident_radiation[grid.index(i, j, 0)];
        sum += g;
        moment += g * grid.cell_center(i, j, 0).y;
      }
      xx += x * x * x * x;
      xy += x * x * (moment / sum - y0);
    }
    const double kappa = xy / xx;
    errors.push_back(std::abs(kappa / exact - 1.0));
    std::printf("%s, %d x %d directions: curvature %.5f (exact %.5f), relative error %.3e\n",
                angular_scheme.c_str(), n_mu, n_phi, kappa, exact, errors.back());
  }
  return errors;
}

TEST(Refraction, BeamCurvatureErrorFallsAtFirstOrderWithUpwindAngles) {
  const std::vector<double> errors = beam_curvature_errors("upwind");
  for (std::size_t k = 1; k < errors.size(); ++k) {
    const double order = std::log2(errors[k - 1] / errors[k]);
    std::printf("observed order %.3f\n", order);
    EXPECT_GT(order, 0.8);  // measured 1.11 and 1.08 (errors 55 %, 25 %, 12 %)
    EXPECT_LT(order, 1.5);
  }
}

TEST(Refraction, BeamCurvatureErrorFallsFasterWithReconstructedAngles) {
  // The beam rides one or two ordinates (a jump in angle at its edges), so the order is
  // below two; it is measured 1.76 and 1.55 (errors 46 %, 14 %, 4.7 %), against 1.1 for
  // the upwind values, and each level's error is below the upwind one's.
  const std::vector<double> errors = beam_curvature_errors("second_order");
  for (std::size_t k = 1; k < errors.size(); ++k) {
    const double order = std::log2(errors[k - 1] / errors[k]);
    std::printf("observed order %.3f\n", order);
    EXPECT_GT(order, 1.4);
  }
  EXPECT_LT(errors.back(), 0.06);  // upwind: 12 %
}

TEST(Refraction, LuneburgLensFocusesTheBeamOnTheFarRim) {
  const std::string deck = ordinate::testing::source_path("examples/benchmarks/luneburg_lens.toml");
  const auto coarse = ordinate::testing::run_deck(deck, {"grid.cells=[40, 40]", "angles.n_phi=24"});
  const auto fine = ordinate::testing::run_deck(deck);
  ASSERT_TRUE(coarse.result.converged && fine.result.converged);
  const Spot a = focal_spot(coarse), b = focal_spot(fine);
  std::printf(
      "focus: coarse peak y %.3f (rim point %.3f) half width %.3f G %.3f; fine %.3f (%.3f) %.3f G "
      "%.3f\n",
      a.peak_y, a.expected_y, a.half_width, a.peak_value, b.peak_y, b.expected_y, b.half_width,
      b.peak_value);
  for (const auto* run : {&coarse, &fine}) {
    const Spot s = focal_spot(*run);
    EXPECT_LT(std::abs(s.peak_y - s.expected_y), run->sim->grid().spacing(1));
    EXPECT_LT(s.half_width, 0.4);  // narrower than the incoming beam's half width
  }
  EXPECT_GT(b.peak_value, a.peak_value);  // refinement sharpens the focus
  EXPECT_GT(b.peak_value, 1.3);           // concentrated above the incoming beam's G of about 1
  EXPECT_LT(std::abs(fine.balance.relative_imbalance()), 1e-6);
  // The reconstructed angles make the sweep nonlinear: Anderson-mixed sweeps, one per
  // iteration, plus the output sweep.
  EXPECT_NE(fine.result.method.find("Anderson"), std::string::npos) << fine.result.method;
  EXPECT_EQ(fine.result.sweeps, fine.result.iterations + 1);
  // With upwind values, Gauss-Seidel sweeps hand over to GMRES, which starts from their
  // last sweep without sweeping again for its right-hand side or first residual.
  const auto upwind = ordinate::testing::run_deck(deck, {"solver.angular_scheme=upwind"});
  EXPECT_NE(upwind.result.method.find("then GMRES"), std::string::npos) << upwind.result.method;
  EXPECT_EQ(upwind.result.sweeps, upwind.result.iterations + 1);
}

}  // namespace

#include <filesystem>

#include "solver/io/vtk_writer.hpp"

namespace {

TEST(Refraction, IndexFieldFromAVtiFileIsSampledNearestOrTrilinear) {
  // Write an index field with the solver's own writer, then read it back as a deck's eta.
  const auto source = run_deck_text(R"(
[grid]
cells = [16, 8]
lower = [0.0, 0.0]
upper = [2.0, 1.0]
[[region]]
sigma_a = 1.0
eta = "1 + 0.5 * x + 0.25 * y"
)");
  const auto dir = std::filesystem::temp_directory_path() / "ordinate_eta_vti";
  std::filesystem::create_directories(dir);
  io::write_vti(dir, "index", 0, 0.0, source.sim->grid(), source.moments, source.sim->materials(),
                source.sim->bins(), Units::natural);
  for (const char* sampling : {"nearest", "trilinear"}) {
    const std::string deck = std::string(R"(
[grid]
cells = [16, 8]
lower = [0.0, 0.0]
upper = [2.0, 1.0]
[[region]]
sigma_a = 1.0
eta = { vti = ")") + (dir / "index_0000.vti").string() +
                             R"(", array = "eta", sampling = ")" + sampling + R"(" }
)";
    const auto run = run_deck_text(deck);
    const auto& a = source.sim->materials().eta;
    const auto& b = run.sim->materials().eta;
    for (std::size_t c = 0; c < a.size(); ++c)
      ASSERT_NEAR(b[c], a[c], 1e-12) << sampling << " cell " << c;
    EXPECT_NE(run.sim->refraction(), nullptr);
  }
  // A finer grid samples between the image's cell centres: trilinear follows the linear
  // profile exactly away from the clamped edge cells.
  const auto fine = run_deck_text(std::string(R"(
[grid]
cells = [32, 16]
lower = [0.0, 0.0]
upper = [2.0, 1.0]
[[region]]
eta = { vti = ")") + (dir / "index_0000.vti").string() +
                                  R"(" }
)");
  const auto& grid = fine.sim->grid();
  for (std::size_t j = 2; j + 2 < grid.cells(1); ++j)
    for (std::size_t i = 2; i + 2 < grid.cells(0); ++i) {
      const auto p = grid.cell_center(i, j, 0);
      EXPECT_NEAR(fine.sim->materials().eta[grid.index(i, j, 0)], 1 + 0.5 * p.x + 0.25 * p.y,
                  1e-12);
    }
  std::filesystem::remove_all(dir);
}

}  // namespace
