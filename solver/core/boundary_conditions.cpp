#include "solver/core/boundary_conditions.hpp"

#include <algorithm>
#include <bit>
#include <cmath>

#include "solver/core/planck.hpp"

namespace ordinate {

std::size_t BoundaryConditions::face_cells(const mesh::StructuredGrid& grid, int axis) {
  return grid.cell_count() / grid.cells(axis);
}

BoundaryConditions::BoundaryConditions(const Scene& scene, const mesh::StructuredGrid& grid,
                                       const quadrature::ProductQuadrature& quadrature, const FrequencyBins& bins,
                                       const std::vector<double>& eta)
    : specs_(scene.boundaries), quadrature_(quadrature), ordinates_(quadrature.size()) {
  const int dim = grid.dimension();
  for (int f = 0; f < 6; ++f) {
    face_cells_[f] = face_cells(grid, f / 2);
    beam_ordinate_[f] = ordinates_;
  }
  for (int f = 0; f < 6; ++f)
    for (std::size_t g = 0; g < bins.count(); ++g)
      isotropic_[f].push_back(specs_[f].temperature
                                  ? planck_bin(bins.edges[g], bins.edges[g + 1], *specs_[f].temperature, scene.units)
                                  : specs_[f].radiance * bins.width(g));

  // Black walls next to a medium of index eta emit eta^2 B (face cells in the kernel's
  // order: x faces [k][j], y faces [k][i], z faces [j][i]).
  const bool unit_index = std::all_of(eta.begin(), eta.end(), [](double e) { return e == 1.0; });
  const auto n = grid.cell_counts();
  for (int f = 0; f < 2 * dim && !unit_index; ++f) {
    if (!specs_[f].temperature) continue;
    const int axis = f / 2;
    const std::size_t layer = f % 2 ? n[axis] - 1 : 0;
    for (std::size_t g = 0; g < bins.count(); ++g)
      for (std::size_t k = 0; k < n[2]; ++k)
        for (std::size_t j = 0; j < n[1]; ++j)
          for (std::size_t i = 0; i < n[0]; ++i) {
            const std::size_t ijk[3] = {i, j, k};
            if (ijk[axis] != layer) continue;
            const double e = eta[g * grid.cell_count() + grid.index(i, j, k)];
            wall_eta2_[f].push_back(e * e);
          }
  }

  // Outflow storage only where a condition reads it.
  for (int f = 0; f < 2 * dim; ++f) {
    const FaceKind k = specs_[f].kind;
    if (k == FaceKind::reflective || k == FaceKind::periodic) {
      const int stored_face = k == FaceKind::reflective ? f : (f ^ 1);
      stored_[stored_face].assign(bins.count() * ordinates_ * face_cells_[stored_face], 0.0);
    }
  }

  // Beams: the incoming ordinate nearest the beam direction carries the flux F dnu.
  for (int f = 0; f < 2 * dim; ++f) {
    if (specs_[f].kind != FaceKind::beam) continue;
    const int axis = f / 2;
    const double inward = f % 2 == 0 ? 1.0 : -1.0;
    double best = -2.0;
    for (std::size_t d = 0; d < ordinates_; ++d) {
      const glm::dvec3& w = quadrature[d].omega;
      if (inward * w[axis] <= 0.0) continue;
      const double dot = w.x * specs_[f].direction.x + w.y * specs_[f].direction.y + w.z * specs_[f].direction.z;
      if (dot > best) best = dot, beam_ordinate_[f] = d;
    }
    if (specs_[f].window) {  // face cells whose centres lie in the window (other axes)
      const auto& [lo, hi] = *specs_[f].window;
      for (std::size_t k = 0; k < n[2]; ++k)
        for (std::size_t j = 0; j < n[1]; ++j)
          for (std::size_t i = 0; i < n[0]; ++i) {
            const std::size_t ijk[3] = {i, j, k};
            if (ijk[axis] != (f % 2 ? n[axis] - 1 : 0)) continue;
            const glm::dvec3 p = grid.cell_center(i, j, k);
            bool inside = true;
            for (int a = 0; a < dim; ++a)
              if (a != axis) inside = inside && p[a] >= lo[a] && p[a] <= hi[a];
            beam_lit_[f].push_back(inside ? 1 : 0);
          }
    }
    const quadrature::Ordinate& o = quadrature[beam_ordinate_[f]];
    for (std::size_t g = 0; g < bins.count(); ++g)
      beam_radiance_[f].push_back(specs_[f].normal_flux * bins.width(g) / (o.weight * std::abs(o.omega[axis])));
  }

  // Sweep order: the sign pattern of an ordinate over the active axes, with each axis's
  // "first" sign the one travelling toward a face reflective on one side only.
  std::array<double, 3> first_sign{1.0, 1.0, 1.0};
  for (int axis = 0; axis < dim; ++axis) {
    const bool lo = specs_[2 * axis].kind == FaceKind::reflective, hi = specs_[2 * axis + 1].kind == FaceKind::reflective;
    const bool periodic = specs_[2 * axis].kind == FaceKind::periodic;
    if (lo && !hi) first_sign[axis] = -1.0;
    if (lo && hi) lagged_ = true, lag_reason_ = "reflective faces on both sides of an axis";
    if (periodic) lagged_ = true, lag_reason_ = "periodic faces";
    for (int f = 2 * axis; f < 2 * axis + 2; ++f)
      if (specs_[f].kind != FaceKind::reflective && specs_[f].kind != FaceKind::periodic) closed_ = false;
  }
  groups_.assign(std::size_t{1} << dim, {});
  for (std::size_t d = 0; d < ordinates_; ++d) {
    std::size_t key = 0;
    for (int axis = 0; axis < dim; ++axis)
      if (quadrature[d].omega[axis] * first_sign[axis] < 0.0) key |= std::size_t{1} << axis;
    groups_[key].push_back(d);
  }
  // Stages: a group whose ordinates travel away from a reflective face reads the
  // outflow of its partners (one sign flipped along that axis), so it runs in a later
  // stage than they; groups of one stage are independent. Stage = how many reflective
  // axes the group travels away from the first sign along.
  std::size_t reflective_axes = 0;
  for (int axis = 0; axis < dim; ++axis)
    if (specs_[2 * axis].kind == FaceKind::reflective || specs_[2 * axis + 1].kind == FaceKind::reflective)
      reflective_axes |= std::size_t{1} << axis;
  stages_.assign(static_cast<std::size_t>(std::popcount(reflective_axes)) + 1, {});
  for (std::size_t key = 0; key < groups_.size(); ++key)
    stages_[static_cast<std::size_t>(std::popcount(key & reflective_axes))].push_back(key);
}

std::size_t BoundaryConditions::state_size() const {
  std::size_t n = 0;
  for (const auto& s : stored_) n += s.size();
  return n;
}
void BoundaryConditions::save_state(double* out) const {
  for (const auto& s : stored_) out = std::copy(s.begin(), s.end(), out);
}
void BoundaryConditions::load_state(const double* in) {
  for (auto& s : stored_) {
    std::copy(in, in + s.size(), s.begin());
    in += s.size();
  }
}

void BoundaryConditions::inflow(int face, std::size_t bin, std::size_t d, std::span<double> values,
                                bool homogeneous) const {
  const BoundarySpec& s = specs_[face];
  if (homogeneous && (s.kind == FaceKind::isotropic || s.kind == FaceKind::beam)) {
    std::fill(values.begin(), values.end(), 0.0);
    return;
  }
  switch (s.kind) {
    case FaceKind::vacuum: std::fill(values.begin(), values.end(), 0.0); return;
    case FaceKind::isotropic:
      std::fill(values.begin(), values.end(), isotropic_[face][bin]);
      if (!wall_eta2_[face].empty())
        for (std::size_t i = 0; i < values.size(); ++i) values[i] *= wall_eta2_[face][bin * values.size() + i];
      return;
    case FaceKind::beam:
      std::fill(values.begin(), values.end(), d == beam_ordinate_[face] ? beam_radiance_[face][bin] : 0.0);
      if (!beam_lit_[face].empty())
        for (std::size_t i = 0; i < values.size(); ++i) values[i] *= beam_lit_[face][i];
      return;
    case FaceKind::reflective: {
      const std::size_t partner = quadrature_.reflected(face / 2, d);
      const double* src = stored_[face].data() + stored_index(bin, partner) * face_cells_[face];
      std::copy(src, src + values.size(), values.begin());
      return;
    }
    case FaceKind::periodic: {
      const int other = face ^ 1;
      const double* src = stored_[other].data() + stored_index(bin, d) * face_cells_[other];
      std::copy(src, src + values.size(), values.begin());
      return;
    }
  }
}

double BoundaryConditions::record_outflow(int face, std::size_t bin, std::size_t d, std::span<const double> values) {
  if (stored_[face].empty()) return 0.0;
  double* dst = stored_[face].data() + stored_index(bin, d) * face_cells_[face];
  double change = 0.0;
  for (std::size_t i = 0; i < values.size(); ++i) {
    change = std::max(change, std::abs(values[i] - dst[i]));
    dst[i] = values[i];
  }
  return change;
}

}  // namespace ordinate
