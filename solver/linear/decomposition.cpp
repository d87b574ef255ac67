#include "solver/linear/decomposition.hpp"

#include <petscdmda.h>

#include <algorithm>
#include <stdexcept>

#include "solver/linear/petsc_runtime.hpp"

namespace ordinate::linear {

std::array<std::size_t, 3> Decomposition::largest_block() const {
  std::array<std::size_t, 3> block{1, 1, 1};
  for (int a = 0; a < 3; ++a)
    if (!cells[static_cast<std::size_t>(a)].empty())
      block[static_cast<std::size_t>(a)] = *std::max_element(
          cells[static_cast<std::size_t>(a)].begin(), cells[static_cast<std::size_t>(a)].end());
  return block;
}

Decomposition decompose(int dimension, const std::array<std::size_t, 3>& cells,
                        const std::array<int, 3>& requested, const std::string& where) {
  ensure_petsc();
  const int size = rank_count();
  // Nothing asked: the last axis kept whole where the others can take the ranks (the KBA
  // layout: the sweep pipelines slab by slab along it, solver/core/transport_solver.hpp),
  // the other axes split as PETSc's DMDA chooses.
  if (dimension >= 2 && size > 1 &&
      std::all_of(requested.begin(), requested.begin() + dimension, [](int r) { return r == 0; })) {
    std::array<int, 3> whole_last = requested;
    whole_last[static_cast<std::size_t>(dimension - 1)] = 1;
    std::size_t across = 1;
    for (int a = 0; a + 1 < dimension; ++a) across *= cells[static_cast<std::size_t>(a)];
    if (across >= static_cast<std::size_t>(size)) try {
        Decomposition d = decompose(dimension, cells, whole_last, "");
        d.chosen_by_petsc = true;
        return d;
      } catch (const std::invalid_argument&) {
        // the other axes cannot take the ranks this way: PETSc chooses every axis
      }
  }
  // The request's own consistency, said in the deck's terms before PETSc would refuse it.
  int fixed = 1;
  bool all_fixed = true;
  std::size_t total_cells = 1;
  for (int a = 0; a < dimension; ++a) {
    const auto i = static_cast<std::size_t>(a);
    total_cells *= cells[i];
    if (requested[i] > 0)
      fixed *= requested[i];
    else
      all_fixed = false;
  }
  const std::string who = where.empty() ? "the decomposition" : where;
  if (all_fixed && fixed != size)
    throw std::invalid_argument(who + ": asks for " + std::to_string(fixed) +
                                " ranks but the run has " + std::to_string(size));
  if (size % fixed != 0)
    throw std::invalid_argument(who + ": " + std::to_string(fixed) +
                                " fixed ranks do not divide the run's " + std::to_string(size));
  if (static_cast<std::size_t>(size) > total_cells)
    throw std::invalid_argument("a grid of " + std::to_string(total_cells) +
                                " cells cannot be split over " + std::to_string(size) + " ranks");

  const auto count = [&](int a) {
    return static_cast<PetscInt>(cells[static_cast<std::size_t>(a)]);
  };
  const auto want = [&](int a) {
    const int r = requested[static_cast<std::size_t>(a)];
    return r > 0 ? static_cast<PetscInt>(r) : PETSC_DECIDE;
  };
  // PETSc's own message for a split it cannot make would go to stderr with a traceback:
  // its errors are returned here instead and said once, in Ordinate's terms.
  PetscPushErrorHandler(PetscReturnErrorHandler, nullptr);
  DM da = nullptr;
  PetscErrorCode code = 0;
  const DMBoundaryType open = DM_BOUNDARY_NONE;
  if (dimension == 1)
    code = DMDACreate1d(PETSC_COMM_WORLD, open, count(0), 1, 1, nullptr, &da);
  else if (dimension == 2)
    code = DMDACreate2d(PETSC_COMM_WORLD, open, open, DMDA_STENCIL_STAR, count(0), count(1),
                        want(0), want(1), 1, 1, nullptr, nullptr, &da);
  else
    code = DMDACreate3d(PETSC_COMM_WORLD, open, open, open, DMDA_STENCIL_STAR, count(0), count(1),
                        count(2), want(0), want(1), want(2), 1, 1, nullptr, nullptr, nullptr, &da);
  if (code == 0) code = DMSetUp(da);
  Decomposition d;
  PetscInt m = 1, n = 1, p = 1;
  if (code == 0)
    code = DMDAGetInfo(da, nullptr, nullptr, nullptr, nullptr, &m, &n, &p, nullptr, nullptr,
                       nullptr, nullptr, nullptr, nullptr);
  const PetscInt* ranges[3] = {nullptr, nullptr, nullptr};
  if (code == 0) code = DMDAGetOwnershipRanges(da, &ranges[0], &ranges[1], &ranges[2]);
  if (code == 0) {
    const PetscInt per_axis[3] = {m, n, p};
    for (int a = 0; a < dimension; ++a) {
      const auto i = static_cast<std::size_t>(a);
      d.ranks[i] = static_cast<int>(per_axis[a]);
      for (PetscInt r = 0; r < per_axis[a]; ++r)
        d.cells[i].push_back(static_cast<std::size_t>(ranges[a][r]));
    }
  }
  DMDestroy(&da);
  PetscPopErrorHandler();
  if (code != 0)
    throw std::invalid_argument(
        who + ": PETSc's DMDA cannot split the grid's cells over " + std::to_string(size) +
        " ranks this way (each rank needs at least one cell along every axis)");
  d.chosen_by_petsc =
      std::all_of(requested.begin(), requested.begin() + dimension, [](int r) { return r == 0; });
  return d;
}

}  // namespace ordinate::linear
