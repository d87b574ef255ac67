#pragma once
// The Poisson problem on a connected graph: (L p)_i = sum over edges at i of (p_i - p_j)
// = r_i, with sum r_i = 0. L is singular (constants), but only differences p_i - p_j
// are wanted: ground node 0 (p_0 = 0, its equation is the sum of the others') and the
// rest is symmetric positive definite, factored exactly by PETSc's sparse Cholesky. A
// direct solve, not an iteration: refraction's photon conservation rests on it to
// round-off.

#include <cstddef>
#include <utility>
#include <vector>

namespace ordinate::linear {

/// Solves L p = r for each right-hand side in `rhs` (each of length `nodes`, summing to
/// zero), replacing it by its p with p_0 = 0.
void solve_graph_poisson(std::size_t nodes,
                         const std::vector<std::pair<std::size_t, std::size_t>>& edges,
                         std::vector<std::vector<double>>& rhs);

}  // namespace ordinate::linear
