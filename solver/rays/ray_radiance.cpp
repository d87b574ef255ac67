#include "solver/rays/ray_radiance.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace ordinate::rays {

namespace {

/// The face cell (the sweep's order: x faces [k][j], y faces [k][i], z faces [j][i]) of
/// cell c on a face normal to `axis`.
std::size_t face_cell(const mesh::StructuredGrid& grid, std::size_t c, int axis) {
  const std::size_t nx = grid.cells(0), ny = grid.cells(1);
  const std::size_t i = c % nx, j = (c / nx) % ny, k = c / (nx * ny);
  return axis == 0 ? k * ny + j : axis == 1 ? k * nx + i : j * nx + i;
}

}  // namespace

std::vector<double> solved_source(const MaterialFields& m, const std::vector<double>& bin_G,
                                  bool emission) {
  std::vector<double> q(m.sigma_s.size());
  for (std::size_t i = 0; i < q.size(); ++i)
    q[i] = ((emission ? m.source[i] : 0.0) + m.sigma_s[i] * bin_G[i] / (4.0 * std::numbers::pi)) /
           (m.eta[i] * m.eta[i]);
  return q;
}

RayRadiance::RayRadiance(const Scene& scene, const mesh::StructuredGrid& grid,
                         const MaterialFields& m, const FrequencyBins& bins,
                         const BoundaryConditions& boundaries, std::vector<double> source,
                         bool walls)
    : scene_(scene),
      grid_(grid),
      materials_(m),
      bins_(bins),
      boundaries_(boundaries),
      sigma_t_(m.sigma_a.size()),
      source_(std::move(source)),
      walls_(walls) {
  for (std::size_t i = 0; i < sigma_t_.size(); ++i) sigma_t_[i] = m.sigma_a[i] + m.sigma_s[i];
  for (std::size_t f = 0; f < 6; ++f) faces_[f] = scene.boundaries[f].kind;
}

RayRadiance::Tracers::Tracers(const RayRadiance& of) {
  const std::size_t paths = of.materials_.dispersive() ? of.bins_.count() : 1;
  for (std::size_t p = 0; p < paths; ++p) {
    indices_.push_back(std::make_unique<PointIndex>(of.scene_, of.bins_.center(p)));
    tracers_.push_back(std::make_unique<RayTracer>(of.grid_, *indices_.back(), of.faces_));
  }
}

RayRadiance::Seen RayRadiance::along(const Tracers& tracers, const glm::dvec3& start,
                                     const glm::dvec3& direction, double* out) const {
  const std::size_t nb = bins_.count(), nc = grid_.cell_count(), paths = tracers.paths();
  Seen seen;
  std::vector<double> transmitted(nb, 1.0);
  std::fill_n(out, nb, 0.0);
  for (std::size_t p = 0; p < paths; ++p) {
    const std::size_t first = paths == 1 ? 0 : p, last = paths == 1 ? nb : p + 1;
    std::size_t last_cell = 0;
    const RayEnd end = tracers.tracer(p).trace(start, direction, [&](const RaySegment& s) {
      last_cell = s.cell;
      bool open = false;
      for (std::size_t g = first; g < last; ++g) {
        const double sig = sigma_t_[g * nc + s.cell], q = source_[g * nc + s.cell];
        const double tau = sig * s.length, attenuation = std::exp(-tau);
        out[g] += transmitted[g] * (tau > 1e-8 ? q / sig * -std::expm1(-tau) : q * s.length);
        transmitted[g] *= attenuation;
        open = open || transmitted[g] > kOpaque;
      }
      return open;
    });
    seen.steps += end.steps;
    seen.too_long = seen.too_long || end.kind == RayEnd::Kind::too_long;
    if (walls_ && end.kind == RayEnd::Kind::face &&
        faces_[static_cast<std::size_t>(end.face)] == FaceKind::isotropic) {
      const int axis = end.face / 2;
      const std::size_t fc = face_cell(grid_, last_cell, axis),
                        count = BoundaryConditions::face_cells(grid_, axis);
      for (std::size_t g = first; g < last; ++g) {
        const double eta_w =
            materials_.wall_eta[static_cast<std::size_t>(end.face)][g * count + fc];
        out[g] += transmitted[g] * boundaries_.wall_radiance(end.face, g, fc) / (eta_w * eta_w);
      }
    }
    const double eta = tracers.index(p).eta(start);
    for (std::size_t g = first; g < last; ++g) out[g] *= eta * eta;
  }
  return seen;
}

}  // namespace ordinate::rays
