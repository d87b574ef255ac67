#pragma once
// Structured Cartesian grid of 1, 2 or 3 dimensions, uniform spacing per axis.

#include <array>
#include <cstddef>
#include <glm/vec3.hpp>
#include <optional>

namespace ordinate::mesh {

/// Cell index into the grid's x-fastest ordering c = (k * ny + j) * nx + i.
struct CellIndex {
  std::size_t value;
};

/// A uniform structured grid. Unused axes (beyond `dimension`) have one cell of unit
/// width, so every kernel can be written for three axes and lose nothing in 1D or 2D.
class StructuredGrid {
 public:
  StructuredGrid(int dimension, std::array<std::size_t, 3> cells, std::array<double, 3> lower,
                 std::array<double, 3> upper);

  int dimension() const { return dimension_; }
  std::size_t cells(int axis) const { return cells_[axis]; }
  const std::array<std::size_t, 3>& cell_counts() const { return cells_; }
  std::size_t cell_count() const { return cells_[0] * cells_[1] * cells_[2]; }
  double lower(int axis) const { return lower_[axis]; }
  double upper(int axis) const { return upper_[axis]; }
  double spacing(int axis) const { return spacing_[axis]; }
  /// Volume of one cell in `dimension` dimensions (length, area or volume).
  double cell_volume() const { return spacing_[0] * spacing_[1] * spacing_[2]; }
  /// Measure of a face normal to `axis` (1 in 1D).
  double face_area(int axis) const { return cell_volume() / spacing_[axis]; }

  std::size_t index(std::size_t i, std::size_t j, std::size_t k) const {
    return (k * cells_[1] + j) * cells_[0] + i;
  }
  glm::dvec3 cell_center(std::size_t i, std::size_t j, std::size_t k) const;

  /// Cell containing point p (components beyond `dimension` are ignored), or nothing
  /// when p lies outside the closed domain.
  std::optional<std::array<std::size_t, 3>> locate(const glm::dvec3& p) const;

 private:
  int dimension_;
  std::array<std::size_t, 3> cells_;
  std::array<double, 3> lower_;
  std::array<double, 3> upper_;
  std::array<double, 3> spacing_;
};

}  // namespace ordinate::mesh
