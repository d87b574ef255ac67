#pragma once
// Implicit time stepping of the transient balance equation. Each step solves
//   (a0 / (v dt) + L) psi^{n+1} = S psi^{n+1} + Q + (h1 psi^n + h2 psi^{n-1}) / (v dt)
// with backward Euler (a0, h1, h2) = (1, 1, 0) or BDF2 (3/2, 2, -1/2; its first step is
// backward Euler), as a steady solve with extra removal and an angular source.

#include <functional>
#include <vector>

#include "solver/core/balance.hpp"
#include "solver/core/simulation.hpp"

namespace ordinate {

struct StepReport {
  int step;     // 1-based
  double time;  // at the end of the step
  const SolveResult& result;
  const Balance& balance;  // storage = d(photon content)/dt of the step included
};

class TimeStepper {
 public:
  explicit TimeStepper(Simulation& sim);
  /// The step count and length a run of this simulation takes (without building one).
  struct Steps {
    int count;
    double length;
  };
  static Steps steps_of(const Simulation& sim);

  double step_length() const { return dt_; }
  int step_count() const { return steps_; }
  /// Raw output moments of the initial condition (as a sweep would accumulate them).
  std::vector<double> initial_moments() const;

  /// Everything a later run needs to continue after `step` exactly as this one would:
  /// the radiance of the last two time levels (the materials follow from the time).
  struct State {
    int step = 0;
    std::vector<double> psi, psi_previous;  // [bin][ordinate][cell]
  };
  State state(int step) const { return {step, psi_, psi_previous_}; }
  /// Continue from a state: the next run() starts at state.step + 1 and reproduces the
  /// uninterrupted run bitwise (same deck, build and thread count).
  void resume(State state);

  /// Runs every step, reporting each; stops at the first step that does not converge
  /// and returns its result (converged = false), else the last step's. A field that
  /// turns invalid at a step's time (found between the samples Simulation checked before
  /// the run) ends it there: converged = false, input_invalid, the diagnosis naming deck
  /// line, value and time; the moments are those of the last completed step.
  SolveResult run(const std::function<void(const StepReport&)>& on_step,
                  const IterationObserver& observer = {});

 private:
  /// One step's BDF weights: removal a0, history h1 (level n) and h2 (level n-1), over c dt.
  struct StepWeights {
    bool bdf2;
    double a0, h1, h2, inv;
  };
  /// The step's history source (h1 n_g^n L^n + h2 n_g^{n-1} L^{n-1}) / (c dt), row by row.
  void history_source(const StepWeights& w, const std::vector<double>& ng_now,
                      const std::vector<double>& ng_before, std::vector<double>& source,
                      int threads, bool parallel) const;
  /// The step's storage, frequency gains, losses and leakage, added to `balance`.
  void add_step_balance(const StepWeights& w, const std::vector<double>& next,
                        const std::vector<double>& ng_now, const std::vector<double>& ng_before,
                        const std::vector<double>& shift_loss, const TimeTerm& term, int threads,
                        bool parallel, Balance& balance) const;
  /// The frequency-shift couplings of a step from the index at its two ends; `loss`
  /// ([bin][cell]) is added to the removal.
  void frequency_shift(const std::vector<double>& eta_old, const std::vector<double>& eta_new,
                       TimeTerm& term, std::vector<double>& loss) const;

  Simulation& sim_;
  double dt_;
  int steps_;
  double speed_;                            // speed of light; the group speed of a cell is c / eta
  std::vector<double> psi_, psi_previous_;  // [bin][ordinate][cell]
  int first_step_ = 1;
  mutable std::vector<char> leaking_;  // [bin][cell] shifting past the first or last edge
};

}  // namespace ordinate
