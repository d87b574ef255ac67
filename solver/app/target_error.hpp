#pragma once
// --target-error EPS: the resolution chosen for an accuracy. The deck's own resolution is
// the pilot: it runs with its companions (app/companions.hpp), whose per-axis errors fit
// error ~ sum_a |e_a| f_a^(-p_a) for each target output (f_a the refinement factor along
// axis a, p_a the order the estimate used) and whose time gives cost ~ T prod f_a^k_a
// (k_a the unknowns' growth, d for space, 2 for angle, 1 for slab angles, bins and
// steps, or the faster growth the companions' times measure). The cheapest factors (between 1/16
// and 64, on a 2^(1/4) ladder) whose predicted error is at most half the target for every target
// output are run; the pilot then serves as that run's companion along the diagonal, so
// the run's own estimate costs no further solve: the measured pilot-to-run difference
// must agree with the model's within a factor 2 (it rescales the predicted error). Where
// it does not, or the estimate misses the target, the run's own companions are solved,
// the fit is redone from them, and one more run follows.

#include "solver/app/commands.hpp"

namespace ordinate::app {

/// run --target-error: exit codes as for run, and 2 where the final estimate misses the target.
int run_to_target(const RunArguments& args);

/// check --target-error: the pilot and its companions are solved, the plan is printed
/// (resolution, predicted error, time and memory); nothing is written.
int plan_to_target(const RunArguments& args);

}  // namespace ordinate::app
