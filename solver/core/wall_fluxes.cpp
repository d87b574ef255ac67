#include "solver/core/wall_fluxes.hpp"

namespace ordinate {

double WallMap::total(const std::vector<double>& per_cell) const {
  double sum = 0.0;
  for (double v : per_cell) sum += v * cell_area;
  return sum;
}

std::vector<WallMap> wall_maps(const SolveResult& result, const mesh::StructuredGrid& grid,
                               const BoundaryConditions& boundaries, std::size_t bins) {
  std::vector<WallMap> maps;
  for (int f = 0; f < 2 * grid.dimension(); ++f) {
    const FaceCurrents& face = result.faces[static_cast<std::size_t>(f)];
    if (boundaries.kind(f) == FaceKind::periodic || face.inflow_map.empty()) continue;
    const int axis = f / 2;
    const std::size_t cells = BoundaryConditions::face_cells(grid, axis);
    WallMap m;
    m.face = f;
    m.cell_area = grid.face_area(axis);
    m.incident.assign(cells, 0.0);
    m.leaving.assign(cells, 0.0);
    m.emitted.assign(cells, 0.0);
    for (std::size_t g = 0; g < bins; ++g) {
      const double reflected = boundaries.reflectivity(f, g);
      for (std::size_t i = 0; i < cells; ++i) {
        const double in = face.outflow_map[g * cells + i], out = face.inflow_map[g * cells + i];
        m.incident[i] += in;
        m.leaving[i] += out;
        m.emitted[i] += out - reflected * in;
      }
    }
    m.centres = BoundaryConditions::face_cell_centres(grid, f);
    maps.push_back(std::move(m));
  }
  return maps;
}

}  // namespace ordinate
