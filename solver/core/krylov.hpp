#pragma once
// Restarted GMRES for the transport fixed point x = A x + b, written as (I - A) x = b,
// with an optional right preconditioner: solves (I - A) P^-1 y = b, x = P^-1 y. The
// preconditioned directions z = P^-1 v are kept, as in flexible GMRES, so an inexact
// (iteratively solved) preconditioner is allowed.

#include <functional>
#include <vector>

namespace ordinate {

using VectorMap = std::function<void(const std::vector<double>& in, std::vector<double>& out)>;

struct GmresReport {
  int iteration;
  double relative_residual;
};

struct GmresResult {
  int iterations = 0;
  bool converged = false;
  std::vector<double> residual_history;  // relative residual after each iteration
};

/// `system` applies I - A; `preconditioner` (may be empty) applies P^-1. x holds the
/// initial guess on entry and the solution on return.
GmresResult gmres(const VectorMap& system, const VectorMap& preconditioner, const std::vector<double>& b,
                  std::vector<double>& x, double tolerance, int max_iterations, int restart,
                  const std::function<bool(const GmresReport&)>& observer = {});

}  // namespace ordinate
