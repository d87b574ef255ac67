#include "solver/core/simulation.hpp"

#include <omp.h>

#include <algorithm>

#include "quadrature/spherical_harmonics.hpp"
#include "solver/terms/frequency_shift.hpp"

namespace ordinate {

Simulation::Simulation(const Scene& scene, int threads)
    : scene_(scene),
      grid_(scene.dimension, scene.cells, scene.lower, scene.upper),
      quadrature_(scene.n_mu, scene.n_phi, scene.polar_axis),
      bins_{scene.frequency_edges},
      materials_(evaluate_materials(scene, grid_, bins_, quadrature_)),
      boundaries_(std::make_unique<BoundaryConditions>(scene, grid_, quadrature_, bins_, materials_.eta)),
      refraction_(Refraction::needed(materials_, scene)
                      ? std::make_unique<Refraction>(grid_, quadrature_, materials_.eta, bins_.count())
                      : nullptr),
      options_{scene.scheme, scene.tolerance, scene.max_iterations, scene.scattering_order, std::max(1, threads),
               scene.acceleration, scene.krylov_restart, scene.redistribution} {
  // The effects report comes from the terms a steady solve of this scene builds.
  const TermSet terms({grid_, quadrature_, bins_, materials_, *boundaries_, nullptr, refraction_.get()}, options_);
  effects_ = decide_effects(scene, materials_, *boundaries_, terms);
  // --threads governs every parallel loop (sweep, sources, couplings, Krylov vectors),
  // not only the sweep: idle OpenMP threads spinning on other cores would skew timings.
  omp_set_num_threads(options_.threads);
}

bool Simulation::time_dependent_fields() const {
  auto timed = [](const std::optional<FieldSpec>& f) { return f && f->time_dependent; };
  return std::any_of(scene_.regions.begin(), scene_.regions.end(), [&](const RegionSpec& r) {
    return timed(r.eta) || timed(r.sigma_a) || timed(r.sigma_s) || timed(r.source) || timed(r.temperature);
  });
}

void Simulation::set_time(double t) {
  materials_ = evaluate_materials(scene_, grid_, bins_, quadrature_, t);
  // Walls (eta_w^2 B) and the angular fluxes depend on the index alone: rebuild them only
  // when it moves, not when just a coefficient or source follows t.
  if (!FrequencyShift::needed(scene_)) return;  // the index is static
  boundaries_ = std::make_unique<BoundaryConditions>(scene_, grid_, quadrature_, bins_, materials_.eta);
  refraction_ = Refraction::needed(materials_, scene_)
                    ? std::make_unique<Refraction>(grid_, quadrature_, materials_.eta, bins_.count())
                    : nullptr;
}

void Simulation::check_fields_over_time(int samples) const {
  if (!scene_.time.transient || !time_dependent_fields()) return;
  for (int k = 0; k <= samples; ++k) {
    const double t = scene_.time.start + (scene_.time.end - scene_.time.start) * k / samples;
    try {
      evaluate_materials(scene_, grid_, bins_, quadrature_, t);
    } catch (const MaterialError& e) {
      throw MaterialError(std::string(e.what()) + " at t = " + std::to_string(t) + " (fields checked at " +
                          std::to_string(samples + 1) + " times across the run)");
    }
  }
}

MomentFields Simulation::moments(const std::vector<double>& raw) const {
  return compute_moments(raw, materials_.group_index, bins_, PhysicalConstants::of(scene_.units),
                         scene_.per_bin_moments);
}

ProblemSize Simulation::size() const {
  ProblemSize s{grid_.cell_count(), quadrature_.size(), bins_.count(), 0};
  const std::size_t cb = s.cells * s.bins;
  const std::size_t terms = materials_.any_scattering() && materials_.any_anisotropy()
                                ? static_cast<std::size_t>(quadrature::harmonic_count(scene_.scattering_order))
                                : 1;
  // materials (4) + sigma_t + source, scatter moments, previous G + output moments + the
  // per-thread moment buffers of the widest sweep + stored boundary faces.
  std::size_t doubles = cb * 5 + cb * terms * 2 + cb + cb * kOutputMoments +
                        static_cast<std::size_t>(options_.threads) * cb * std::max<std::size_t>(terms, kOutputMoments);
  std::size_t faces = 0;
  for (int f = 0; f < 2 * grid_.dimension(); ++f)
    if (scene_.boundaries[f].kind == FaceKind::reflective || scene_.boundaries[f].kind == FaceKind::periodic)
      faces += s.bins * s.ordinates * BoundaryConditions::face_cells(grid_, f / 2);
  doubles += faces;
  const std::size_t angular = s.unknowns();
  // GMRES: its basis, the preconditioned copies when DSA preconditions, and a few work
  // vectors, each as long as the unknowns it iterates on (the scattering moments, the
  // stored faces, and the whole angular flux where a term stores it). "auto" may hand a
  // solve without scattering over to GMRES too.
  const bool scattering = materials_.any_scattering();
  const bool stores_flux = refraction_ || FrequencyShift::needed(scene_) || !materials_.sigma_a_angular.empty() ||
                           !materials_.sigma_s_angular.empty();
  const bool krylov = options_.acceleration == Acceleration::gmres ||
                      (options_.acceleration == Acceleration::automatic &&
                       (scattering || refraction_ || boundaries_->lagged() || FrequencyShift::needed(scene_)));
  if (krylov) {
    const std::size_t restart = static_cast<std::size_t>(options_.krylov_restart);
    const std::size_t basis = restart + 1 + (scattering ? restart : 0) + 6;
    doubles += basis * (cb * terms + faces + (stores_flux ? angular : 0));
  }
  if (!materials_.angular_source.empty()) doubles += angular;
  // psi^n, psi^{n-1}, psi^{n+1}, the history source and the solver's external inflow.
  if (scene_.time.transient) doubles += 5 * angular;
  // psi and its inflow, the removal of every ordinate, and each thread's batch inflow.
  if (refraction_) doubles += 2 * angular + s.ordinates * s.cells * s.bins +
                              static_cast<std::size_t>(options_.threads) * (s.ordinates >> grid_.dimension()) * s.cells;
  s.memory_bytes = doubles * sizeof(double);
  return s;
}

SolveResult Simulation::solve(const TimeTerm* time, const IterationObserver& observer) {
  TransportSolver solver({grid_, quadrature_, bins_, materials_, *boundaries_, time, refraction_.get()}, options_);
  return solver.solve(observer);
}

}  // namespace ordinate
