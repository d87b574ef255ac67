#include "mesh/grid.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ordinate::mesh {

StructuredGrid::StructuredGrid(int dimension, std::array<std::size_t, 3> cells,
                               std::array<double, 3> lower, std::array<double, 3> upper)
    : dimension_(dimension), cells_(cells), lower_(lower), upper_(upper) {
  if (dimension < 1 || dimension > 3)
    throw std::invalid_argument("grid dimension must be 1, 2 or 3");
  for (int a = 0; a < 3; ++a) {
    if (a >= dimension) {
      cells_[a] = 1;
      lower_[a] = 0.0;
      upper_[a] = 1.0;
    }
    if (cells_[a] == 0) throw std::invalid_argument("grid needs at least one cell per axis");
    if (!(upper_[a] > lower_[a])) throw std::invalid_argument("grid upper must exceed lower");
    spacing_[a] = (upper_[a] - lower_[a]) / static_cast<double>(cells_[a]);
  }
}

glm::dvec3 StructuredGrid::cell_center(std::size_t i, std::size_t j, std::size_t k) const {
  const std::array<std::size_t, 3> ijk{i, j, k};
  glm::dvec3 p(0.0);
  for (int a = 0; a < 3; ++a) {
    p[a] = a < dimension_ ? lower_[a] + (static_cast<double>(ijk[a]) + 0.5) * spacing_[a] : 0.0;
  }
  return p;
}

std::optional<std::array<std::size_t, 3>> StructuredGrid::locate(const glm::dvec3& p) const {
  std::array<std::size_t, 3> ijk{0, 0, 0};
  for (int a = 0; a < dimension_; ++a) {
    if (p[a] < lower_[a] || p[a] > upper_[a]) return std::nullopt;
    const double s = std::floor((p[a] - lower_[a]) / spacing_[a]);
    ijk[a] = std::min(static_cast<std::size_t>(std::max(s, 0.0)), cells_[a] - 1);
  }
  return ijk;
}

}  // namespace ordinate::mesh
