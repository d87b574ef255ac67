#include "solver/core/probes.hpp"

#include <algorithm>
#include <cmath>

#include "solver/core/first_collision.hpp"

namespace ordinate {

double interpolate(const mesh::StructuredGrid& grid, const std::vector<double>& field,
                   std::size_t stride, std::size_t component, const glm::dvec3& p) {
  std::size_t lo[3] = {0, 0, 0};
  double t[3] = {0.0, 0.0, 0.0};
  for (int a = 0; a < grid.dimension(); ++a) {
    const double s = (p[a] - grid.lower(a)) / grid.spacing(a) - 0.5;  // in cell-centre units
    const double n = static_cast<double>(grid.cells(a));
    const double clamped = std::clamp(s, 0.0, n - 1.0);
    const double base = std::min(std::floor(clamped), std::max(n - 2.0, 0.0));
    lo[a] = static_cast<std::size_t>(base);
    t[a] = grid.cells(a) > 1 ? clamped - base : 0.0;
  }
  double value = 0.0;
  for (int corner = 0; corner < 8; ++corner) {
    double w = 1.0;
    std::size_t ijk[3];
    bool valid = true;
    for (int a = 0; a < 3; ++a) {
      const int bit = (corner >> a) & 1;
      if (bit && (a >= grid.dimension() || grid.cells(a) == 1)) {
        valid = false;
        break;
      }
      w *= bit ? t[a] : 1.0 - t[a];
      ijk[a] = lo[a] + static_cast<std::size_t>(bit);
    }
    if (!valid || w == 0.0) continue;
    value += w * field[grid.index(ijk[0], ijk[1], ijk[2]) * stride + component];
  }
  return value;
}

double box_average(const mesh::StructuredGrid& grid, const std::vector<double>& field,
                   const glm::dvec3& lower, const glm::dvec3& upper, std::size_t* cells_used) {
  double sum = 0.0;
  std::size_t n = 0;
  for (std::size_t k = 0; k < grid.cells(2); ++k)
    for (std::size_t j = 0; j < grid.cells(1); ++j)
      for (std::size_t i = 0; i < grid.cells(0); ++i) {
        const glm::dvec3 c = grid.cell_center(i, j, k);
        bool inside = true;
        for (int a = 0; a < grid.dimension(); ++a)
          inside = inside && c[a] >= lower[a] && c[a] <= upper[a];
        if (!inside) continue;
        sum += field[grid.index(i, j, k)];
        ++n;
      }
  if (cells_used) *cells_used = n;
  return n ? sum / static_cast<double>(n) : 0.0;
}

MomentFields sample(const mesh::StructuredGrid& grid, const MomentFields& m, const glm::dvec3& p) {
  MomentFields s;
  s.cells = 1;
  auto add = [&](const MomentFields& f, double sign) {
    auto field = [&](const std::vector<double>& from, std::vector<double>& to, std::size_t stride,
                     std::size_t rows, std::size_t cells) {
      if (from.empty()) return;
      to.resize(stride * rows, 0.0);
      for (std::size_t r = 0; r < rows; ++r)
        for (std::size_t k = 0; k < stride; ++k)
          to[r * stride + k] +=
              sign * (cells == 1 ? from[r * stride + k]
                                 : interpolate(grid, from, stride, k + r * cells * stride, p));
    };
    const std::size_t bins = f.cells ? f.bin_incident_radiation.size() / f.cells : 0;
    field(f.incident_radiation, s.incident_radiation, 1, 1, f.cells);
    field(f.energy_density, s.energy_density, 1, 1, f.cells);
    field(f.photon_density, s.photon_density, 1, 1, f.cells);
    field(f.irradiance, s.irradiance, 3, 1, f.cells);
    field(f.pressure, s.pressure, 9, 1, f.cells);
    field(f.bin_incident_radiation, s.bin_incident_radiation, 1, bins, f.cells);
    field(f.bin_energy_density, s.bin_energy_density, 1, bins, f.cells);
  };
  add(m, 1.0);
  if (m.exact) {
    add(m.exact->at_cells, -1.0);
    add(m.exact->at(grid, p), 1.0);
  }
  return s;
}

MomentFields sample_probe(const mesh::StructuredGrid& grid, const MomentFields& m,
                          const glm::dvec3& p) {
  return m.gather ? m.gather->at(grid, p) : sample(grid, m, p);
}

}  // namespace ordinate
