// Beams along curved rays (solver/rays/beam_deposition.hpp, the first-collision method for
// beams in a graded index): a beam focused by a 2D graded-index rod against an independent
// forward integration of the same rays (scripts/reference/beam_rays.py), the photon
// balance to round-off, and discrete ordinates alone missing the focus.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "tests/support/deck_runner.hpp"

namespace {

struct RowComparison {
  double worst = 0.0;  // relative to the reference, where it is above a tenth of its peak
  int peak = -1, reference_peak = -1;  // the brightest cell along the rows
};

RowComparison compare_rows(const ordinate::testing::DeckRun& run, const nlohmann::json& rows) {
  RowComparison out;
  const std::size_t nx = run.sim->grid().cells(0);
  double top = 0.0, best = -1.0, best_reference = -1.0;
  for (const auto& [row, values] : rows.items())
    for (double v : values) top = std::max(top, v);
  for (const auto& [row, values] : rows.items()) {
    const std::size_t j = std::stoul(row);
    for (std::size_t i = 0; i < nx; ++i) {
      const double ref = values[i].get<double>(), got = run.moments.incident_radiation[j * nx + i];
      if (ref > 0.1 * top) out.worst = std::max(out.worst, std::abs(got / ref - 1.0));
      if (got > best) best = got, out.peak = static_cast<int>(i);
      if (ref > best_reference) best_reference = ref, out.reference_peak = static_cast<int>(i);
    }
  }
  return out;
}

TEST(CurvedBeam, AGradedRodFocusesTheBeamWhereTheRaysDo) {
  const auto reference = nlohmann::json::parse(std::ifstream(
      ordinate::testing::source_path("tests/regression/decks/beam_rays_reference.json")));
  const std::string deck =
      ordinate::testing::source_path("tests/regression/decks/beam_grin_2d.toml");
  const auto run = ordinate::testing::run_deck(deck);
  ASSERT_TRUE(run.result.converged);
  ASSERT_TRUE(run.result.first_collision) << "the beam must be traced";
  const RowComparison traced = compare_rows(run, reference["rows"]);
  std::printf(
      "traced beam: worst %.2f %% on the axis rows, brightest cell %d (rays: %d), "
      "%zu rays, imbalance %.2e\n",
      100.0 * traced.worst, traced.peak, traced.reference_peak, run.result.first_collision->rays,
      run.balance.relative_imbalance());
  EXPECT_LT(traced.worst, 0.05);
  EXPECT_EQ(traced.peak, traced.reference_peak);
  EXPECT_LT(std::abs(run.balance.relative_imbalance()), 1e-12);
  EXPECT_LT(std::abs(run.result.first_collision->uncollided_imbalance), 1e-12);
  // The same beam carried by the ordinates nearest it: the focus smeared and misplaced.
  const auto ordinates = ordinate::testing::run_deck(deck, {"solver.first_collision=\"off\""});
  const RowComparison sn = compare_rows(ordinates, reference["rows"]);
  std::printf("discrete ordinates alone: worst %.0f %%, brightest cell %d\n", 100.0 * sn.worst,
              sn.peak);
  EXPECT_GT(sn.worst, 0.2);
}

}  // namespace

namespace {

/// The warnings of a 2D beam deck that the ordinates carry (first collision off).
std::vector<std::string> beam_warnings_of(const std::string& direction, int n_phi,
                                          const std::string& first_collision = "off") {
  const auto sim = ordinate::testing::run_deck_text(
      R"(
[grid]
cells = [4, 4]
lower = [0, 0]
upper = [1, 1]
[angles]
n_mu = 4
n_phi = )" +
      std::to_string(n_phi) +
      R"(
[[region]]
sigma_a = 1.0
[boundary]
xmin = { beam = { direction = )" +
      direction + R"(, flux = 1.0 } }
[solver]
first_collision = ")" +
      first_collision + "\"\n");
  return sim.sim->warnings();
}

TEST(BeamWarning, OrdinatesStraddlingABeamWiderThanThreeDegreesAreNamed) {
  // n_phi = 8: azimuths 22.5 degrees either side of x, the beam travels as two beams.
  const auto wide = beam_warnings_of("[1.0, 0.0, 0.0]", 8);
  ASSERT_EQ(wide.size(), 1u);
  EXPECT_NE(wide[0].find("up to 22.5 degrees"), std::string::npos) << wide[0];
  EXPECT_NE(wide[0].find("n_phi = 180"), std::string::npos) << wide[0];
  // n_phi = 96: 1.9 degrees either side, within 3: no warning.
  EXPECT_TRUE(beam_warnings_of("[1.0, 0.0, 0.0]", 96).empty());
  // Along an azimuth node (22.5 degrees, n_phi = 8) one azimuth carries it exactly.
  EXPECT_TRUE(beam_warnings_of("[0.9238795325112867, 0.3826834323650898, 0.0]", 8).empty());
  // Traced by the first-collision source, the ordinates do not carry it.
  EXPECT_TRUE(beam_warnings_of("[1.0, 0.0, 0.0]", 8, "auto").empty());
}

}  // namespace
