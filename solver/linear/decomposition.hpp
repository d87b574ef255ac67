#pragma once
// How the structured grid splits across the ranks of a run: PETSc's DMDA decides (or
// takes the deck's [parallel] ranks), each rank owning one block of cells for every
// ordinate and bin. `ordinate check` reports it; solver/app/distributed.cpp solves on it.

#include <array>
#include <cstddef>
#include <string>
#include <vector>

namespace ordinate::linear {

struct Decomposition {
  std::array<int, 3> ranks{1, 1, 1};              // the process grid
  std::array<std::vector<std::size_t>, 3> cells;  // the cells of each rank row along each axis
  bool chosen_by_petsc = true;                    // false: the deck's parallel.ranks
  /// The cells of the largest block along each axis (every axis's largest share).
  std::array<std::size_t, 3> largest_block() const;
};

/// The decomposition of a grid of `cells` (`dimension` axes) over this run's ranks, with
/// `requested[a]` ranks along axis a where > 0 and PETSc's choice where 0. Throws
/// std::invalid_argument, saying why, when the request cannot split the ranks or cells
/// (`where` names the deck key in the message).
Decomposition decompose(int dimension, const std::array<std::size_t, 3>& cells,
                        const std::array<int, 3>& requested, const std::string& where);

}  // namespace ordinate::linear
