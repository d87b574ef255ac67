#pragma once
// Runs a deck in-process for tests: the same path as `ordinate run`, minus the files.

#include <memory>
#include <string>
#include <vector>

#include "solver/core/balance.hpp"
#include "solver/core/moments.hpp"
#include "solver/core/simulation.hpp"

namespace ordinate::testing {

struct DeckRun {
  std::unique_ptr<Simulation> sim;
  SolveResult result;
  MomentFields moments;
  Balance balance;
};

/// The incoming ordinate (omega_x > 0) nearest `direction`: the one a beam on xmin rides
/// (the rule of BoundaryConditions, restated independently for the checks).
glm::dvec3 beam_ordinate(const quadrature::ProductQuadrature& quadrature,
                         const glm::dvec3& direction);
/// The direction of the (first) ordinate that carries the beam on `face` of a run.
glm::dvec3 beam_carrier(const DeckRun& run, int face);

/// Path of a file under the source tree.
std::string source_path(const std::string& relative);

DeckRun run_deck(const std::string& path, const std::vector<std::string>& overrides = {},
                 int threads = 2);
/// Writes `toml` to a temporary deck and runs it.
DeckRun run_deck_text(const std::string& toml, const std::vector<std::string>& overrides = {},
                      int threads = 2);
/// Writes `toml` to a temporary file and returns its path.
std::string write_temp_deck(const std::string& toml);

}  // namespace ordinate::testing
