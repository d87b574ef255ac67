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
