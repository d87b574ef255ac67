#pragma once
// Error bars for a run: companion runs of the same deck coarsened along each axis it
// resolves (space 2h and 4h; angle n_mu/2, n_phi/2 and /4; frequency half and a quarter
// of the bins where there are several; time 2 dt and 4 dt in transients), whose
// differences from the run estimate each output's error per axis
// (solver/core/error_estimate.hpp) and G's error in every cell.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "solver/core/balance.hpp"
#include "solver/core/error_estimate.hpp"
#include "solver/core/moments.hpp"
#include "solver/core/simulation.hpp"

namespace ordinate::app {

/// An output of a solution with its name: probes' and averages' G (with the deck's
/// references), absorption, and the outflow through each face; `every` false leaves out
/// balance terms negligible beside the balance's size (no bar is worth giving them).
struct NamedOutput {
  std::string name, key;  // as OutputError's
  double value;
  std::optional<double> reference;
};
std::vector<NamedOutput> named_outputs(const Simulation& sim, const MomentFields& moments,
                                       const Balance& balance, bool every = false);

/// A scene solved the way a run solves it (steady, or stepped to its end), without output.
struct SolvedScene {
  std::unique_ptr<Simulation> sim;
  SolveResult result;    // the last step's in a transient, with iterations summed and
                         // converged only if every step converged
  Balance balance;       // the last step's in a transient
  MomentFields moments;  // bins summed
  double seconds = 0.0;  // setup and solve
};
/// `initial`: scattering moments a steady solve starts from (Simulation::solve).
/// `traced`: a computed first-collision source to reuse (Simulation's constructor).
SolvedScene solve_scene(const Scene& scene, int threads,
                        const std::vector<double>* initial = nullptr,
                        std::shared_ptr<FirstCollision> traced = nullptr);

/// Runs the companions of `run` (the deck and overrides it was read from) and estimates
/// the errors of its outputs. Companions that fail to read or converge leave their axis
/// out (axes_not_estimated says why); `progress` prints one line per companion.
/// `run_scatter_moments` (the run's SolveResult::scatter_moments, when given) warm-starts
/// the companions on the run's grid, and restricted to theirs the space companions.
ErrorEstimate estimate_errors(const std::string& deck, const std::vector<std::string>& overrides,
                              const Simulation& run, const MomentFields& run_moments,
                              const Balance& run_balance, double run_seconds, int threads,
                              bool progress,
                              const std::vector<double>* run_scatter_moments = nullptr);

/// Terminal report: one line per output, flags spelled out.
void print_error_estimate(const ErrorEstimate& e);

}  // namespace ordinate::app
