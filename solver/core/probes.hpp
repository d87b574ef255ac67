#pragma once
// Values of a cell field at arbitrary points: multilinear interpolation between cell
// centres, constant within half a cell of the domain boundary.

#include <cstddef>
#include <vector>

#include "mesh/grid.hpp"
#include "solver/core/moments.hpp"

namespace ordinate {

/// field[c * stride + component] at point p (p must lie inside the domain).
double interpolate(const mesh::StructuredGrid& grid, const std::vector<double>& field,
                   std::size_t stride, std::size_t component, const glm::dvec3& p);

/// Every moment of `m` at p, as a one-cell MomentFields: interpolated, except for an exact
/// part (m.exact), which is evaluated at p itself.
MomentFields sample(const mesh::StructuredGrid& grid, const MomentFields& m, const glm::dvec3& p);

/// A probe's moments: the fields' gather where they carry one (a final gather), else sample().
MomentFields sample_probe(const mesh::StructuredGrid& grid, const MomentFields& m,
                          const glm::dvec3& p);

/// Volume average of field over the cells whose centres lie in [lower, upper].
double box_average(const mesh::StructuredGrid& grid, const std::vector<double>& field,
                   const glm::dvec3& lower, const glm::dvec3& upper, std::size_t* cells_used);

}  // namespace ordinate
