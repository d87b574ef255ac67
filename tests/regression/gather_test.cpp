// Probes by final gather (solver/rays/final_gather.hpp, output.probe_method): curved rays
// from the point over the sphere through the solved source. An emitting absorber's G at
// a point against the chord integral over directions; Kobayashi problem 1 case ii at
// 10/3-cm cells and 8 x 16 ordinates against its Monte Carlo references (interpolated
// probes miss 14 of 30 points by more than 5 %).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "solver/core/probes.hpp"
#include "tests/support/deck_runner.hpp"

namespace {

/// The straight chord from p along unit d to the unit cube's boundary.
double to_boundary(const glm::dvec3& p, const glm::dvec3& d) {
  double t = 1e300;
  for (int a = 0; a < 3; ++a) {
    if (d[a] > 0.0) t = std::min(t, (1.0 - p[a]) / d[a]);
    if (d[a] < 0.0) t = std::min(t, -p[a] / d[a]);
  }
  return t;
}

TEST(FinalGather, AnEmittingAbsorbersProbeIsTheChordIntegralOverDirections) {
  // G(p) = integral over 4 pi of (q / kappa)(1 - e^(-kappa S(omega))) d omega.
  const auto run = ordinate::testing::run_deck_text(R"(
[grid]
cells = [12, 12, 12]
lower = [0.0, 0.0, 0.0]
upper = [1.0, 1.0, 1.0]
[angles]
n_mu = 4
n_phi = 8
[[region]]
sigma_a = 1.5
source = 1.0
[output]
vtk = false
probes = [[0.3, 0.45, 0.6], [0.05, 0.5, 0.5]]
probe_method = "final_gather"
)");
  ASSERT_TRUE(run.moments.gather) << "the probes must be gathered";
  for (const glm::dvec3& p : run.sim->scene().probes) {
    double exact = 0.0;  // midpoint rule on a fine (mu, phi) grid
    const int nmu = 400, nphi = 800;
    for (int a = 0; a < nmu; ++a)
      for (int b = 0; b < nphi; ++b) {
        const double mu = -1.0 + (a + 0.5) * 2.0 / nmu,
                     phi = (b + 0.5) * 2.0 * std::numbers::pi / nphi;
        const double s = std::sqrt(1.0 - mu * mu);
        const double S = to_boundary(p, {s * std::cos(phi), s * std::sin(phi), mu});
        exact += (1.0 / 1.5) * (1.0 - std::exp(-1.5 * S)) * (2.0 / nmu) *
                 (2.0 * std::numbers::pi / nphi);
      }
    const double gathered =
        ordinate::sample_probe(run.sim->grid(), run.moments, p).incident_radiation[0];
    const double interpolated =
        ordinate::sample(run.sim->grid(), run.moments, p).incident_radiation[0];
    std::printf("probe (%.2f, %.2f, %.2f): gathered %.6f, exact %.6f, interpolated S_N %.6f\n", p.x,
                p.y, p.z, gathered, exact, interpolated);
    EXPECT_NEAR(gathered / exact, 1.0, 5e-3);
  }
}

TEST(FinalGather, KobayashiCaseTwoMeetsEveryDetectorAtEightBySixteenOrdinates) {
  const std::string deck = ordinate::testing::source_path("examples/benchmarks/kobayashi1_ii.toml");
  const std::vector<std::string> coarse{"grid.cells=[30,30,30]", "angles.n_mu=8",
                                        "angles.n_phi=16"};
  const auto run = ordinate::testing::run_deck(deck, coarse);
  ASSERT_TRUE(run.result.first_collision);
  ASSERT_TRUE(run.moments.gather) << "auto: ray effects expected in a scattering medium";
  const auto& scene = run.sim->scene();
  ASSERT_EQ(scene.probe_references.size(), 30u);
  double worst = 0.0, worst_interpolated = 0.0;
  int over = 0;
  for (std::size_t p = 0; p < scene.probes.size(); ++p) {
    const double ref = scene.probe_references[p];
    const double g =
        ordinate::sample_probe(run.sim->grid(), run.moments, scene.probes[p]).incident_radiation[0];
    const double i =
        ordinate::sample(run.sim->grid(), run.moments, scene.probes[p]).incident_radiation[0];
    worst = std::max(worst, std::abs(g / ref - 1.0));
    worst_interpolated = std::max(worst_interpolated, std::abs(i / ref - 1.0));
    over += std::abs(i / ref - 1.0) > 0.05 ? 1 : 0;
  }
  std::printf(
      "Kobayashi 1ii, 30^3, 8 x 16: gathered worst %.2f %%; interpolated worst %.1f %% "
      "(%d of 30 over 5 %%)\n",
      100.0 * worst, 100.0 * worst_interpolated, over);
  EXPECT_LT(worst, 0.05);
  EXPECT_GT(worst_interpolated, 0.1);  // what the gather is for
}

}  // namespace
