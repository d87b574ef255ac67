#pragma once
// Restarted GMRES for the transport fixed point x = A x + b, written as (I - A) x = b,
// with an optional right preconditioner: solves (I - A) P^-1 y = b, x = P^-1 y. PETSc's
// KSP does the work: GMRES (modified Gram-Schmidt) without a preconditioner, flexible
// GMRES with one, since an inexact, iteratively solved preconditioner (DSA) changes
// from one application to the next. The operator is a PETSc shell matrix over
// Ordinate's own sweep; the vectors wrap the caller's storage (no copies).

#include <cstddef>
#include <functional>
#include <vector>

namespace ordinate {

/// out = M in over vectors of the solve's length.
using VectorMap = std::function<void(const double* in, double* out)>;

struct GmresReport {
  int iteration;
  double relative_residual;
};

struct GmresResult {
  int iterations = 0;
  bool converged = false;
  std::vector<double>
      residual_history;  // relative residual ||b - (I - A) x|| / ||b|| after each iteration
};

/// `system` applies I - A; `preconditioner` (may be empty) applies P^-1. x holds the
/// initial guess on entry and the solution on return. `observer` sees every iteration
/// and stops the solve by returning false (x then holds the iterate so far).
/// `across_ranks`: b and x are this rank's part of vectors spread over the run's ranks
/// (every rank calls it together; the maps apply this rank's part).
/// `reference_norm` > 0: residuals are relative to it instead of ||b|| (a correction
/// equation whose right-hand side is a residual, measured against the original ||b||).
GmresResult gmres(const VectorMap& system, const VectorMap& preconditioner,
                  const std::vector<double>& b, std::vector<double>& x, double tolerance,
                  int max_iterations, int restart,
                  const std::function<bool(const GmresReport&)>& observer = {},
                  bool across_ranks = false, double reference_norm = 0.0);

}  // namespace ordinate
