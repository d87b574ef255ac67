#include "solver/core/problem_size.hpp"

#include <algorithm>

#include "quadrature/spherical_harmonics.hpp"
#include "solver/core/moments.hpp"
#include "solver/problem/boundary_conditions.hpp"
#include "solver/terms/frequency_shift.hpp"

namespace ordinate {

namespace {

bool set(const std::optional<FieldSpec>& f) {
  return f && (f->is_expression() || f->sampled || f->constant != 0.0);
}

bool varies(const std::optional<FieldSpec>& f) { return f && (f->is_expression() || f->sampled); }

}  // namespace

ProblemSize estimate_size(const Scene& scene, const mesh::StructuredGrid& grid,
                          std::size_t ordinates, int threads, const MemoryDrivers& m) {
  ProblemSize s{grid.cell_count(), ordinates, scene.frequency_edges.size() - 1, 0};
  const std::size_t cb = s.cells * s.bins;
  const std::size_t terms =
      m.scattering && m.anisotropic
          ? static_cast<std::size_t>(quadrature::harmonic_count(scene.scattering_order))
          : 1;
  // materials (4) + sigma_t + source, scatter moments, previous G + output moments + the
  // per-thread moment buffers of the widest sweep + stored boundary faces.
  std::size_t doubles =
      cb * 5 + cb * terms * 2 + cb + cb * kOutputMoments +
      static_cast<std::size_t>(threads) * cb * std::max<std::size_t>(terms, kOutputMoments);
  std::size_t faces = 0;
  for (int f = 0; f < 2 * grid.dimension(); ++f)
    if (scene.boundaries[f].kind == FaceKind::reflective ||
        scene.boundaries[f].kind == FaceKind::periodic ||
        (scene.boundaries[f].kind == FaceKind::isotropic && scene.boundaries[f].grey()))
      faces += s.bins * s.ordinates * BoundaryConditions::face_cells(grid, f / 2);
  doubles += faces;
  const std::size_t angular = s.unknowns();
  // GMRES: its basis, the preconditioned copies when DSA preconditions, and a few work
  // vectors, each as long as the unknowns it iterates on (the scattering moments, the
  // stored faces, and the whole angular flux where a term stores it). "auto" may hand a
  // solve without scattering over to GMRES too.
  const bool shift = FrequencyShift::needed(scene);
  const bool stores_flux = m.directional_coefficients > 0 || m.refraction || shift;
  // Refraction's reconstructed angles make the sweep nonlinear: Anderson mixing instead,
  // its iterate, sweep, residual, their last two and kAndersonDepth differences of each.
  const bool mixing = m.refraction && scene.angular_scheme == AngularScheme::second_order &&
                      scene.acceleration != Acceleration::none;
  const bool krylov = !mixing && (scene.acceleration == Acceleration::gmres ||
                                  (scene.acceleration == Acceleration::automatic &&
                                   (m.scattering || m.refraction || m.lagged || shift)));
  if (mixing) doubles += (5 + 2 * 6) * (cb * terms + faces + angular);
  if (krylov) {
    const std::size_t restart = static_cast<std::size_t>(scene.krylov_restart);
    const std::size_t basis = restart + 1 + (m.scattering ? restart : 0) + 6;
    doubles += basis * (cb * terms + faces + (stores_flux ? angular : 0));
  }
  // A term that reads psi: the solver's stored psi and its inflow rows, which a steady
  // refracting sweep without a frequency shift or per-direction terms never reads.
  const bool inflow_rows = !m.refraction || shift || m.directional_coefficients > 0 ||
                           m.angular_source || scene.time.transient;
  if (stores_flux) doubles += (inflow_rows ? 2 : 1) * angular;
  // sigma(omega): the coefficients and the removal of every ordinate.
  if (m.directional_coefficients > 0)
    doubles += (static_cast<std::size_t>(m.directional_coefficients) + 1) * angular;
  // Directional emission and the solver's external inflow it fills.
  if (m.angular_source) doubles += 2 * angular;
  // psi^n, psi^{n-1}, psi^{n+1}, the history source and the solver's external inflow.
  if (scene.time.transient) doubles += 5 * angular;
  // Refraction: each thread's batch inflow, the index field's face values (its angular
  // outflow rates are recomputed per cell, not stored) and every cell's upwind order of
  // its ordinates (2 bytes per unknown).
  // Reconstructed angles: each face slot's value ratio mu, four per unknown.
  if (m.refraction)
    doubles += static_cast<std::size_t>(threads) * (s.ordinates >> grid.dimension()) * s.cells +
               2 * static_cast<std::size_t>(grid.dimension()) * cb + (angular + 3) / 4 +
               (scene.angular_scheme == AngularScheme::second_order ? 4 * angular : 0);
  // The image fields the deck read, held for the run (sampled at every time level).
  for (const RegionSpec& r : scene.regions)
    for (const auto* f : {&r.sigma_a, &r.sigma_s, &r.source, &r.temperature, &r.eta})
      if (*f && (*f)->sampled) doubles += (*f)->sampled->values.size();
  s.memory_bytes = doubles * sizeof(double);
  return s;
}

MemoryDrivers drivers_at_most(const Scene& scene) {
  MemoryDrivers m;
  bool directional_absorption = false, directional_scattering = false, temperature = false;
  for (const RegionSpec& r : scene.regions) {
    directional_absorption = directional_absorption || (r.sigma_a && r.sigma_a->directional);
    temperature = temperature || r.temperature.has_value();
    m.scattering = m.scattering || set(r.sigma_s);
    m.anisotropic = m.anisotropic || (r.henyey_greenstein_g && *r.henyey_greenstein_g != 0.0);
    directional_scattering = directional_scattering || (r.sigma_s && r.sigma_s->directional);
    m.angular_source = m.angular_source || (r.source && r.source->directional);
    m.refraction = m.refraction || (!scene.refraction_forced_off && r.eta &&
                                    (varies(r.eta) || r.shape.kind != ShapeKind::everywhere));
  }
  m.directional_coefficients = int(directional_absorption) + int(directional_scattering);
  m.angular_source =
      m.angular_source || (directional_absorption && temperature);  // sigma_a(omega) B
  for (const BoundarySpec& b : scene.boundaries)
    m.lagged = m.lagged || b.kind == FaceKind::reflective || b.kind == FaceKind::periodic;
  return m;
}

MemoryDrivers drivers_at_least(const Scene&) { return {}; }

std::size_t field_bytes_at_most(const Scene& scene, std::size_t cells, std::size_t ordinates) {
  const std::size_t cb = cells * (scene.frequency_edges.size() - 1);
  const MemoryDrivers m = drivers_at_most(scene);
  // sigma_a, sigma_s, source, eta, group index per bin; hg_g and temperature per cell;
  // the directional arrays per ordinate; refraction's per-face index coefficients.
  std::size_t doubles = 5 * cb + 2 * cells;
  doubles +=
      static_cast<std::size_t>(m.directional_coefficients + int(m.angular_source)) * cb * ordinates;
  if (m.refraction) doubles += 2 * static_cast<std::size_t>(scene.dimension) * cb;
  return doubles * sizeof(double);
}

}  // namespace ordinate
