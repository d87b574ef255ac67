#pragma once
// What each boundary face exchanges with the medium, per face cell: the flux incident on
// the wall (the medium's outflow), the flux leaving it (the inflow the boundary sends
// in), the part of that the wall emits (leaving less what it reflects), and the net
// flux into the wall, incident - leaving: the wall's radiative heat load. Per unit area,
// summed over bins, from the output sweep's maps (TransportProblem::wall_maps).

#include <string>
#include <vector>

#include "mesh/grid.hpp"
#include "solver/core/transport_solver.hpp"
#include "solver/problem/boundary_conditions.hpp"

namespace ordinate {

struct WallMap {
  int face = 0;
  double cell_area = 0.0;
  std::vector<glm::dvec3> centres;                 // [face cell] on the face plane
  std::vector<double> incident, leaving, emitted;  // [face cell] per unit area
  double total(const std::vector<double>& per_cell) const;
  double net(std::size_t cell) const { return incident[cell] - leaving[cell]; }
};

/// One map per face of the grid's dimensions that is not periodic; empty when the solve
/// kept no maps.
std::vector<WallMap> wall_maps(const SolveResult& result, const mesh::StructuredGrid& grid,
                               const BoundaryConditions& boundaries, std::size_t bins);

}  // namespace ordinate
