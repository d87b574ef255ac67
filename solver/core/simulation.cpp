#include "solver/core/simulation.hpp"

#include <omp.h>

#include <algorithm>
#include <cstdio>
#include <limits>

#include "solver/core/planck.hpp"
#include "solver/terms/frequency_shift.hpp"

namespace ordinate {

namespace {

/// A warning for each extreme temperature (coldest and hottest emitting cell or wall)
/// whose black-body emission the bins capture less than 1 % of.
std::vector<std::string> emission_warnings(const Scene& scene, const MaterialFields& m, const FrequencyBins& bins) {
  double lo = std::numeric_limits<double>::infinity(), hi = 0.0;
  auto include = [&](double t) {
    if (t > 0.0) lo = std::min(lo, t), hi = std::max(hi, t);
  };
  if (m.thermal)
    for (double t : m.temperature) include(t);  // NaN where a cell does not emit: ignored
  for (const BoundarySpec& b : scene.boundaries)
    if (b.temperature) include(*b.temperature);
  std::vector<std::string> out;
  if (!(hi > 0.0)) return out;
  const PhysicalConstants pc = PhysicalConstants::of(scene.units);
  for (double t : hi > lo ? std::vector<double>{lo, hi} : std::vector<double>{hi}) {
    double captured = 0.0;
    for (std::size_t g = 0; g < bins.count(); ++g) captured += planck_fraction(bins.edges[g], bins.edges[g + 1], t, scene.units);
    if (captured >= 0.01) continue;
    const double peak = boltzmann(scene.units) * t / pc.h;  // k T / h
    char buf[400];
    std::snprintf(buf, sizeof buf,
                  "the bins (%g to %g) hold %.2g %% of the black-body emission at T = %g: most of what that "
                  "temperature emits is outside them; 0.05 to 20 k T / h = %.3g to %.3g holds all but ~1e-5",
                  bins.edges.front(), bins.edges.back(), 100.0 * captured, t, 0.05 * peak, 20.0 * peak);
    out.emplace_back(buf);
  }
  return out;
}

/// A field uses t (the reader allows it in transient decks only).
bool uses_time(const Scene& scene) {
  auto timed = [](const std::optional<FieldSpec>& f) { return f && f->time_dependent; };
  return scene.time.transient && std::any_of(scene.regions.begin(), scene.regions.end(), [&](const RegionSpec& r) {
           return timed(r.eta) || timed(r.sigma_a) || timed(r.sigma_s) || timed(r.source) || timed(r.temperature);
         });
}

}  // namespace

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
  warnings_ = emission_warnings(scene, materials_, bins_);
  // --threads governs every parallel loop (sweep, sources, couplings, Krylov vectors),
  // not only the sweep: idle OpenMP threads spinning on other cores would skew timings.
  omp_set_num_threads(options_.threads);
}


void validate_fields(const Scene& scene, int samples, std::size_t slab_bytes) {
  const std::size_t ordinates = static_cast<std::size_t>(scene.n_mu) * static_cast<std::size_t>(scene.n_phi);
  const std::size_t slab_cells = std::max<std::size_t>(1, slab_bytes / field_bytes_at_most(scene, 1, ordinates));
  const int axis = scene.dimension - 1;  // the slowest axis of the [cell] layout
  const std::size_t n = scene.cells[static_cast<std::size_t>(axis)];
  std::size_t layer = 1;
  for (int a = 0; a < axis; ++a) layer *= scene.cells[static_cast<std::size_t>(a)];
  const std::size_t layers = std::max<std::size_t>(1, slab_cells / layer);
  const quadrature::ProductQuadrature quadrature(scene.n_mu, scene.n_phi, scene.polar_axis);
  const FrequencyBins bins{scene.frequency_edges};
  const bool timed = uses_time(scene);
  const int times = timed ? samples + 1 : 1;
  const double lo = scene.lower[static_cast<std::size_t>(axis)], hi = scene.upper[static_cast<std::size_t>(axis)];
  for (std::size_t k0 = 0; k0 < n; k0 += layers) {
    const std::size_t k1 = std::min(n, k0 + layers);
    auto cells = scene.cells;
    auto lower = scene.lower, upper = scene.upper;
    cells[static_cast<std::size_t>(axis)] = k1 - k0;
    lower[static_cast<std::size_t>(axis)] = lo + (hi - lo) * static_cast<double>(k0) / static_cast<double>(n);
    upper[static_cast<std::size_t>(axis)] = k1 == n ? hi : lo + (hi - lo) * static_cast<double>(k1) / static_cast<double>(n);
    const mesh::StructuredGrid slab(scene.dimension, cells, lower, upper);
    for (int k = 0; k < times; ++k) {
      const double t = timed ? scene.time.start + (scene.time.end - scene.time.start) * k / samples : 0.0;
      try {
        evaluate_materials(scene, slab, bins, quadrature, t);
      } catch (const MaterialError& e) {
        if (!timed) throw;
        throw MaterialError(std::string(e.what()) + " at t = " + std::to_string(t) + " (fields checked at " +
                            std::to_string(samples + 1) + " times across the run)");
      }
    }
  }
}

bool Simulation::time_dependent_fields() const { return uses_time(scene_); }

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
  if (uses_time(scene_)) validate_fields(scene_, samples);
}

MomentFields Simulation::moments(const std::vector<double>& raw, bool per_bin) const {
  return compute_moments(raw, materials_.group_index, bins_, PhysicalConstants::of(scene_.units), per_bin);
}

ProblemSize Simulation::size() const {
  MemoryDrivers m;
  m.scattering = materials_.any_scattering();
  m.anisotropic = materials_.any_anisotropy();
  m.directional_coefficients = int(!materials_.sigma_a_angular.empty()) + int(!materials_.sigma_s_angular.empty());
  m.angular_source = !materials_.angular_source.empty();
  m.refraction = refraction_ != nullptr;
  m.lagged = boundaries_->lagged();
  return estimate_size(scene_, grid_, quadrature_.size(), options_.threads, m);
}

SolveResult Simulation::solve(const TimeTerm* time, const IterationObserver& observer) {
  TransportSolver solver({grid_, quadrature_, bins_, materials_, *boundaries_, time, refraction_.get()}, options_);
  return solver.solve(observer);
}

}  // namespace ordinate
