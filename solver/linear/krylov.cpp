#include "solver/linear/krylov.hpp"

#include <petscksp.h>

#include <algorithm>
#include <cmath>

#include "solver/linear/petsc_runtime.hpp"
#include "solver/linear/petsc_util.hpp"
#include "solver/linear/ranks.hpp"

namespace ordinate {
namespace {

struct Context {
  const VectorMap* system;
  const VectorMap* preconditioner;
  const std::function<bool(const GmresReport&)>* observer;
  double b_norm, tolerance;
  GmresResult* result;
  double last_relative = 1.0;
  bool stopped = false;
};

void check(PetscErrorCode code, const char* call) { linear::check(code, call, "transport GMRES"); }

PetscErrorCode apply_system(Mat A, Vec in, Vec out) {
  void* raw = nullptr;
  PetscCall(MatShellGetContext(A, &raw));
  return linear::with_arrays(in, out, *static_cast<const Context*>(raw)->system);
}

PetscErrorCode apply_preconditioner(PC pc, Vec in, Vec out) {
  void* raw = nullptr;
  PetscCall(PCShellGetContext(pc, &raw));
  return linear::with_arrays(in, out, *static_cast<const Context*>(raw)->preconditioner);
}

// The stopping rule and the per-iteration report in one place: ||r|| / ||b|| <= tolerance
// (the unpreconditioned residual: right preconditioning keeps it), the observer's veto,
// and a non-finite residual.
PetscErrorCode converged(KSP, PetscInt iteration, PetscReal residual_norm,
                         KSPConvergedReason* reason, void* raw) {
  auto* ctx = static_cast<Context*>(raw);
  const double relative = residual_norm / ctx->b_norm;
  *reason = KSP_CONVERGED_ITERATING;
  ctx->last_relative = relative;
  // A restart tests its recomputed true residual under the iteration count it started
  // from: that replaces the estimate recorded for that iteration, and is reported once.
  std::vector<double>& history = ctx->result->residual_history;
  if (iteration > 0 && static_cast<std::size_t>(iteration) == history.size()) {
    history.back() = relative;
  } else if (iteration > 0) {
    ctx->result->iterations = static_cast<int>(iteration);
    history.push_back(relative);
    if (*ctx->observer && !(*ctx->observer)({static_cast<int>(iteration), relative})) {
      ctx->stopped = true;
      *reason = KSP_DIVERGED_BREAKDOWN;
      return 0;
    }
  }
  if (!std::isfinite(relative))
    *reason = KSP_DIVERGED_NANORINF;
  else if (relative <= ctx->tolerance)
    *reason = KSP_CONVERGED_RTOL;
  return 0;
}

}  // namespace

GmresResult gmres(const VectorMap& system, const VectorMap& preconditioner,
                  const std::vector<double>& b, std::vector<double>& x, double tolerance,
                  int max_iterations, int restart,
                  const std::function<bool(const GmresReport&)>& observer, bool across_ranks,
                  double reference_norm) {
  GmresResult result;
  double rhs_norm = 0.0;
  for (double v : b) rhs_norm += v * v;
  if (across_ranks) rhs_norm = linear::sum_over_ranks(rhs_norm);
  rhs_norm = std::sqrt(rhs_norm);
  const double b_norm = reference_norm > 0.0 ? reference_norm : rhs_norm;
  if (rhs_norm == 0.0) {
    std::fill(x.begin(), x.end(), 0.0);
    result.converged = true;
    return result;
  }
  linear::ensure_petsc();
  Context ctx{&system, &preconditioner, &observer, b_norm, tolerance, &result};
  const auto n = static_cast<PetscInt>(b.size());
  const MPI_Comm comm = across_ranks ? PETSC_COMM_WORLD : PETSC_COMM_SELF;
  const PetscInt global = across_ranks ? PETSC_DETERMINE : n;
  Vec vb = nullptr, vx = nullptr;
  Mat A = nullptr;
  KSP ksp = nullptr;
  check(VecCreateMPIWithArray(comm, 1, n, global, b.data(), &vb), "VecCreateMPIWithArray");
  check(VecCreateMPIWithArray(comm, 1, n, global, x.data(), &vx), "VecCreateMPIWithArray");
  check(MatCreateShell(comm, n, n, global, global, &ctx, &A), "MatCreateShell");
  check(MatShellSetOperation(A, MATOP_MULT, reinterpret_cast<void (*)(void)>(apply_system)),
        "MatShellSetOperation");
  check(KSPCreate(comm, &ksp), "KSPCreate");
  check(KSPSetOperators(ksp, A, A), "KSPSetOperators");
  PC pc = nullptr;
  check(KSPGetPC(ksp, &pc), "KSPGetPC");
  if (preconditioner) {
    check(KSPSetType(ksp, KSPFGMRES), "KSPSetType");
    check(PCSetType(pc, PCSHELL), "PCSetType");
    check(PCShellSetContext(pc, &ctx), "PCShellSetContext");
    check(PCShellSetApply(pc, apply_preconditioner), "PCShellSetApply");
  } else {
    check(KSPSetType(ksp, KSPGMRES), "KSPSetType");
    check(KSPGMRESSetOrthogonalization(ksp, KSPGMRESModifiedGramSchmidtOrthogonalization),
          "KSPGMRESSetOrthogonalization");
    check(PCSetType(pc, PCNONE), "PCSetType");
  }
  check(KSPGMRESSetRestart(ksp, restart), "KSPGMRESSetRestart");
  check(KSPSetPCSide(ksp, PC_RIGHT), "KSPSetPCSide");
  check(KSPSetNormType(ksp, KSP_NORM_UNPRECONDITIONED), "KSPSetNormType");
  check(KSPSetTolerances(ksp, tolerance, 0.0, PETSC_DEFAULT, max_iterations), "KSPSetTolerances");
  check(KSPSetConvergenceTest(ksp, converged, &ctx, nullptr), "KSPSetConvergenceTest");
  // A zero start needs no residual product: r = b (one sweep fewer for every cold solve).
  bool zero_start = std::all_of(x.begin(), x.end(), [](double v) { return v == 0.0; });
  if (across_ranks) zero_start = !linear::any_over_ranks(!zero_start);
  check(KSPSetInitialGuessNonzero(ksp, zero_start ? PETSC_FALSE : PETSC_TRUE),
        "KSPSetInitialGuessNonzero");
  // The user's PETSc options (solver.petsc_options, prefix "transport_") come last.
  check(KSPSetOptionsPrefix(ksp, "transport_"), "KSPSetOptionsPrefix");
  check(KSPSetFromOptions(ksp), "KSPSetFromOptions");
  const PetscErrorCode solved = KSPSolve(ksp, vb, vx);
  KSPConvergedReason reason = KSP_CONVERGED_ITERATING;
  KSPGetConvergedReason(ksp, &reason);
  KSPDestroy(&ksp);
  MatDestroy(&A);
  VecDestroy(&vx);
  VecDestroy(&vb);
  check(solved, "KSPSolve");
  result.converged = !ctx.stopped && reason > 0 && std::isfinite(ctx.last_relative) &&
                     (ctx.last_relative <= tolerance || reason == KSP_CONVERGED_HAPPY_BREAKDOWN);
  return result;
}

}  // namespace ordinate
