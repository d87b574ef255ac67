#pragma once
// DSA's error equation across the ranks of a distributed run. Each rank holds the
// operator (diffusion.hpp, the form consistent with the scheme) on its block grown by the
// operator's reach — 2 cells for the cell form (its centred gradients), 1 for the vertex
// form — so that every row it owns (its cells, or its vertices: each rank owns the low
// vertex layer of its block, the last rank the domain's high one too) is the whole grid's
// row exactly. PETSc's DMDA, with the transport's decomposition, fills the grown block's
// ghost values (coefficients, right-hand side, iterates) from the neighbouring ranks, and
// one conjugate-gradient KSP per bin over PETSC_COMM_WORLD solves the distributed system
// (Jacobi-preconditioned, options prefix "diffusion_", as the serial solve), so that the
// correction equals the serial one to round-off.

#include <array>
#include <memory>
#include <vector>

#include "solver/core/diffusion.hpp"
#include "solver/problem/transport_problem.hpp"

namespace ordinate {

/// The correction solve of the block `grid` (this rank's cells) of a run split as
/// `ranks` says. Every rank builds it together, and calls solve() together.
std::unique_ptr<DiffusionSolver> make_block_diffusion(SpatialScheme scheme,
                                                      const mesh::StructuredGrid& grid,
                                                      const MaterialFields& materials,
                                                      const std::array<BoundarySpec, 6>& boundaries,
                                                      const std::vector<double>* extra_removal,
                                                      const RankFaces& ranks);

}  // namespace ordinate
