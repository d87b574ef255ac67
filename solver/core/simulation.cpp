#include "solver/core/simulation.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <numbers>

#include "solver/core/probe_gather.hpp"
#include "solver/linear/petsc_runtime.hpp"
#include "solver/linear/ranks.hpp"
#include "solver/problem/planck.hpp"
#include "solver/terms/frequency_shift.hpp"

namespace ordinate {

namespace {

/// A warning for each extreme temperature (coldest and hottest emitting cell or wall)
/// whose black-body emission the bins capture less than 1 % of.
std::vector<std::string> emission_warnings(const Scene& scene, const MaterialFields& m,
                                           const FrequencyBins& bins) {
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
    for (std::size_t g = 0; g < bins.count(); ++g)
      captured += planck_fraction(bins.edges[g], bins.edges[g + 1], t, scene.units);
    if (captured >= 0.01) continue;
    const double peak = boltzmann(scene.units) * t / pc.h;  // k T / h
    char buf[400];
    std::snprintf(
        buf, sizeof buf,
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
  return scene.time.transient &&
         (BoundaryConditions::time_dependent(scene) ||
          std::any_of(scene.regions.begin(), scene.regions.end(), [&](const RegionSpec& r) {
            return timed(r.eta) || timed(r.sigma_a) || timed(r.sigma_s) || timed(r.source) ||
                   timed(r.temperature);
          }));
}

}  // namespace

Simulation::Simulation(const Scene& scene, int threads) : Simulation(scene, threads, nullptr) {}

Simulation::Simulation(const Scene& scene, int threads, std::shared_ptr<FirstCollision> traced)
    : scene_(scene),
      grid_(scene.dimension, scene.cells, scene.lower, scene.upper),
      quadrature_(scene.n_mu, scene.n_phi, scene.polar_axis),
      bins_{scene.frequency_edges},
      materials_(evaluate_materials(scene, grid_, bins_, quadrature_)),
      boundaries_(std::make_unique<BoundaryConditions>(scene, grid_, quadrature_, bins_,
                                                       materials_.wall_eta)),
      refraction_(Refraction::needed(materials_, scene)
                      ? std::make_unique<Refraction>(grid_, quadrature_, materials_.eta,
                                                     materials_.wall_eta, bins_.count(),
                                                     scene.angular_scheme)
                      : nullptr),
      options_{scene.scheme,           scene.tolerance,      scene.max_iterations,
               scene.scattering_order, std::max(1, threads), scene.acceleration,
               scene.krylov_restart,   scene.redistribution} {
  const FirstCollisionDecision first =
      decide_first_collision(scene, materials_, refraction_ != nullptr);
  if (scene.first_collision == FirstCollisionMode::on && !first.possible)
    throw MaterialError(scene.first_collision_where +
                        " = \"on\": not possible for this scene: " + first.reason);
  if (first.on) {
    bool same = traced && !traced->cell_moments().empty() && traced->bins() == bins_.count();
    for (int a = 0; a < 3 && same; ++a)
      same = traced->grid().cells(a) == grid_.cells(a) &&
             traced->grid().lower(a) == grid_.lower(a) &&
             traced->grid().spacing(a) == grid_.spacing(a);
    first_collision_ =
        same ? std::move(traced)
             : std::make_shared<FirstCollision>(scene_, grid_, materials_, bins_, *boundaries_,
                                                refraction_ != nullptr || scene_.dimension != 3);
    first_collision_traced_ = same;
    if (first_collision_->traces_beams()) boundaries_->leave_beams_to_first_collision();
    if (first_collision_->traces_walls()) boundaries_->leave_walls_to_first_collision();
  }
  // The effects report comes from the terms a steady solve of this scene builds.
  const std::vector<double> no_uncollided(first.on ? materials_.bins * materials_.cells : 0, 0.0);
  const TermSet terms(
      {grid_, quadrature_, bins_, materials_, *boundaries_, nullptr, refraction_.get(),
       first.on ? &no_uncollided : nullptr, nullptr, &scene_.deck_terms},
      options_);
  effects_ = decide_effects(scene, materials_, *boundaries_, terms);
  effects_.push_back({"first_collision", first.on, first.reason});
  const ProbeGatherDecision gather =
      decide_probe_gather(scene_, materials_, first_collision_ != nullptr);
  gather_probes_ = gather.on;
  effects_.push_back({"final_gather", gather.on, gather.reason});
  warnings_ = emission_warnings(scene, materials_, bins_);
  for (const std::string& w : boundaries_->beam_warnings()) warnings_.push_back(w);
  // A solve that iterates may need a Krylov or diffusion solve: PETSc starts here, so
  // that its start-up is not counted in the solve's time.
  if (terms.needs().iterates || boundaries_->lagged() || !scene.petsc_options.empty())
    linear::ensure_petsc(scene.petsc_options);
  // --threads governs every parallel loop (sweep, sources, couplings, Krylov vectors),
  // not only the sweep: idle OpenMP threads spinning on other cores would skew timings.
  omp_set_num_threads(options_.threads);
}

void validate_fields(const Scene& scene, int samples, std::size_t slab_bytes) {
  const std::size_t ordinates =
      static_cast<std::size_t>(scene.n_mu) * static_cast<std::size_t>(scene.n_phi);
  const std::size_t slab_cells =
      std::max<std::size_t>(1, slab_bytes / field_bytes_at_most(scene, 1, ordinates));
  const int axis = scene.dimension - 1;  // the slowest axis of the [cell] layout
  const std::size_t n = scene.cells[static_cast<std::size_t>(axis)];
  std::size_t layer = 1;
  for (int a = 0; a < axis; ++a) layer *= scene.cells[static_cast<std::size_t>(a)];
  const std::size_t layers = std::max<std::size_t>(1, slab_cells / layer);
  const quadrature::ProductQuadrature quadrature(scene.n_mu, scene.n_phi, scene.polar_axis);
  const FrequencyBins bins{scene.frequency_edges};
  const bool timed = uses_time(scene);
  const int times = timed ? samples + 1 : 1;
  const double lo = scene.lower[static_cast<std::size_t>(axis)],
               hi = scene.upper[static_cast<std::size_t>(axis)];
  for (std::size_t k0 = 0; k0 < n; k0 += layers) {
    const std::size_t k1 = std::min(n, k0 + layers);
    auto cells = scene.cells;
    auto lower = scene.lower, upper = scene.upper;
    cells[static_cast<std::size_t>(axis)] = k1 - k0;
    lower[static_cast<std::size_t>(axis)] =
        lo + (hi - lo) * static_cast<double>(k0) / static_cast<double>(n);
    upper[static_cast<std::size_t>(axis)] =
        k1 == n ? hi : lo + (hi - lo) * static_cast<double>(k1) / static_cast<double>(n);
    const mesh::StructuredGrid slab(scene.dimension, cells, lower, upper);
    for (int k = 0; k < times; ++k) {
      const double t =
          timed ? scene.time.start + (scene.time.end - scene.time.start) * k / samples : 0.0;
      try {
        evaluate_materials(scene, slab, bins, quadrature, t);
      } catch (const MaterialError& e) {
        if (!timed) throw;
        throw MaterialError(std::string(e.what()) + " at t = " + std::to_string(t) +
                            " (fields checked at " + std::to_string(samples + 1) +
                            " times across the run)");
      }
    }
  }
  if (!timed || !BoundaryConditions::time_dependent(scene)) return;
  // Face values in t at the same times (they need only the faces, not the fields).
  const mesh::StructuredGrid grid(scene.dimension, scene.cells, scene.lower, scene.upper);
  std::array<std::vector<double>, 6> unit_eta;
  for (int f = 0; f < 2 * scene.dimension; ++f)
    unit_eta[static_cast<std::size_t>(f)].assign(
        bins.count() * BoundaryConditions::face_cells(grid, f / 2), 1.0);
  for (int k = 0; k <= samples; ++k) {
    const double t = scene.time.start + (scene.time.end - scene.time.start) * k / samples;
    try {
      const BoundaryConditions faces(scene, grid, quadrature, bins, unit_eta, t);
    } catch (const MaterialError& e) {
      throw MaterialError(std::string(e.what()) + " (boundary values checked at " +
                          std::to_string(samples + 1) + " times across the run)");
    }
  }
}

bool Simulation::time_dependent_fields() const { return uses_time(scene_); }

void Simulation::set_time(double t) {
  materials_ = evaluate_materials(scene_, grid_, bins_, quadrature_, t);
  // Walls (eta_w^2 B) and the angular fluxes depend on the index alone: rebuild them only
  // when it moves, not when just a coefficient or source follows t; a face whose value is
  // an expression in t is evaluated again.
  const bool index_moves = FrequencyShift::needed(scene_);
  if (!index_moves) {
    if (BoundaryConditions::time_dependent(scene_)) rebuild_boundaries(t);
    return;
  }
  if (rank_faces_) {
    share_face_index();
    materials_.graded_elsewhere = index_graded_across_ranks();
  }
  rebuild_boundaries(t);
  refraction_ =
      Refraction::needed(materials_, scene_)
          ? std::make_unique<Refraction>(grid_, quadrature_, materials_.eta, materials_.wall_eta,
                                         bins_.count(), scene_.angular_scheme)
          : nullptr;
}

void Simulation::rebuild_boundaries(double t) {
  boundaries_ = std::make_unique<BoundaryConditions>(scene_, grid_, quadrature_, bins_,
                                                     materials_.wall_eta, t);
  // What first collision traces stays its own (as at construction).
  if (first_collision_ && first_collision_->traces_beams())
    boundaries_->leave_beams_to_first_collision();
  if (first_collision_ && first_collision_->traces_walls())
    boundaries_->leave_walls_to_first_collision();
}

bool Simulation::index_graded_across_ranks() const {
  // Graded somewhere in the domain: the ranks' extremes of eta differ (in some bin).
  bool graded = false;
  for (std::size_t g = 0; g < materials_.bins; ++g) {
    const auto first = materials_.eta.begin() + static_cast<std::ptrdiff_t>(g * materials_.cells);
    const auto [lo, hi] =
        std::minmax_element(first, first + static_cast<std::ptrdiff_t>(materials_.cells));
    const double top = linear::max_over_ranks(*hi), bottom = -linear::max_over_ranks(-*lo);
    graded = graded || top - bottom > 1e-14 * top;
  }
  return graded;
}

void Simulation::share_face_index() {
  // Each face shared with another rank's block carries the two cells' mean eta^2 (as the
  // whole grid's interior faces do): this block's layer of eta goes to the rank across,
  // whose layer comes back, face cells in the face's own order ([bin][face cell]).
  const std::size_t nb = bins_.count(), nc = grid_.cell_count();
  const auto& n = grid_.cell_counts();
  std::array<std::vector<double>, 6> theirs;
  for (int f = 0; f < 2 * grid_.dimension(); ++f) {
    if (!rank_faces_->interface(f)) continue;
    const int axis = f / 2;
    const std::size_t layer = f % 2 ? n[static_cast<std::size_t>(axis)] - 1 : 0;
    std::vector<double> mine;
    for (std::size_t g = 0; g < nb; ++g)
      for (std::size_t k = 0; k < n[2]; ++k)
        for (std::size_t j = 0; j < n[1]; ++j)
          for (std::size_t i = 0; i < n[0]; ++i) {
            const std::size_t at[3] = {i, j, k};
            if (at[axis] == layer) mine.push_back(materials_.eta[g * nc + grid_.index(i, j, k)]);
          }
    theirs[static_cast<std::size_t>(f)].resize(mine.size());
    linear::send_to(rank_faces_->neighbour[static_cast<std::size_t>(f)], kIndexTag + axis, mine);
    materials_.wall_eta[static_cast<std::size_t>(f)] = std::move(mine);
  }
  for (int f = 0; f < 2 * grid_.dimension(); ++f) {
    if (!rank_faces_->interface(f)) continue;
    std::vector<double>& other = theirs[static_cast<std::size_t>(f)];
    linear::receive_from(rank_faces_->neighbour[static_cast<std::size_t>(f)], kIndexTag + f / 2,
                         other);
    std::vector<double>& wall = materials_.wall_eta[static_cast<std::size_t>(f)];
    for (std::size_t p = 0; p < wall.size(); ++p)
      wall[p] = std::sqrt(0.5 * (wall[p] * wall[p] + other[p] * other[p]));
  }
  linear::wait_for_sends();
}

void Simulation::check_fields_over_time(int samples) const {
  if (uses_time(scene_)) validate_fields(scene_, samples);
}

MomentFields Simulation::moments(const std::vector<double>& raw, bool per_bin) const {
  const PhysicalConstants constants = PhysicalConstants::of(scene_.units);
  MomentFields m = compute_moments(raw, materials_.group_index, bins_, constants, per_bin);
  add_radiative_source(m, raw, materials_);
  if (first_collision_ && !first_collision_->cell_moments().empty()) {
    auto exact = std::make_shared<ExactPart>();
    exact->at_cells = compute_moments(first_collision_->cell_moments(), materials_.group_index,
                                      bins_, constants, per_bin);
    exact->source = first_collision_;
    exact->group_index = materials_.group_index;
    exact->bins = &bins_;
    exact->constants = constants;
    exact->per_bin = per_bin;
    m.exact = std::move(exact);
  }
  if (gather_probes_) {
    // One cache per solution: a fingerprint of its raw moments says whether it is the last.
    std::size_t print = 1469598103934665603ull;
    for (double v : raw) {
      std::uint64_t bits;
      std::memcpy(&bits, &v, sizeof bits);
      print = (print ^ bits) * 1099511628211ull;
    }
    if (!gather_cache_ || gather_cache_->fingerprint != print) {
      gather_cache_ = std::make_shared<GatherCache>();
      gather_cache_->fingerprint = print;
    }
    const std::vector<double> bin_G =
        per_bin ? m.bin_incident_radiation
                : compute_moments(raw, materials_.group_index, bins_, constants, true)
                      .bin_incident_radiation;
    m.gather = std::make_shared<GatheredProbes>(scene_, grid_, materials_, bins_, *boundaries_,
                                                bin_G, first_collision_, constants, per_bin,
                                                options_.threads, gather_cache_);
  }
  return m;
}

ProblemSize Simulation::size() const { return size_of_block(grid_); }

ProblemSize Simulation::size_of_block(const mesh::StructuredGrid& block) const {
  return estimate_size(scene_, block, quadrature_.size(), options_.threads, memory_drivers());
}

MemoryDrivers Simulation::memory_drivers() const {
  MemoryDrivers m;
  m.scattering = materials_.any_scattering();
  m.anisotropic = materials_.any_anisotropy();
  m.directional_coefficients =
      int(!materials_.sigma_a_angular.empty()) + int(!materials_.sigma_s_angular.empty());
  m.angular_source = !materials_.angular_source.empty();
  m.refraction = refraction_ != nullptr;
  m.lagged = boundaries_->lagged();
  return m;
}

SolveResult Simulation::solve(const TimeTerm* time, const IterationObserver& observer,
                              const std::vector<double>* initial) {
  const bool first = first_collision_ && !time;  // steady scenes only (first_collision.hpp)
  if (first && !first_collision_traced_) first_collision_->compute(options_.threads);
  const std::vector<double>* uncollided = first ? &first_collision_->cell_G()
                                          : !time && !block_uncollided_.empty() ? &block_uncollided_
                                                                                : nullptr;
  TransportSolver solver(
      {grid_, quadrature_, bins_, materials_, *boundaries_, time, refraction_.get(), uncollided,
       rank_faces_ ? &*rank_faces_ : nullptr, &scene_.deck_terms, scene_.wall_maps},
      options_);
  SolveResult result = solver.solve(observer, initial);
  if (first) add_first_collision(result);
  return result;
}

void Simulation::take_uncollided(std::vector<double> block_G, bool beams, bool walls) {
  block_uncollided_ = std::move(block_G);
  if (beams) boundaries_->leave_beams_to_first_collision();
  if (walls) boundaries_->leave_walls_to_first_collision();
}

void Simulation::add_first_collision(SolveResult& result) const {
  // Each part's balance: the collided one gains the first collisions sigma_s G_u, the
  // uncollided one the emission, and loses sigma_t G_u and its leakage.
  const std::vector<double>& uncollided = first_collision_->cell_moments();
  const std::size_t nc = grid_.cell_count();
  const double volume = grid_.cell_volume();
  double collided_gain = 0.0, collided_loss = 0.0, uncollided_gain = 0.0, uncollided_loss = 0.0;
  for (std::size_t gc = 0; gc < bins_.count() * nc; ++gc) {
    const double g_u = uncollided[gc * kOutputMoments + kG],
                 g_c = result.moments[gc * kOutputMoments + kG];
    collided_gain += materials_.sigma_s[gc] * g_u * volume;
    collided_loss += materials_.sigma_a[gc] * g_c * volume;
    uncollided_gain += 4.0 * std::numbers::pi * materials_.source[gc] * volume;
    uncollided_loss += (materials_.sigma_a[gc] + materials_.sigma_s[gc]) * g_u * volume;
  }
  for (int f = 0; f < 6; ++f)
    for (std::size_t g = 0; g < bins_.count() && g < result.faces[f].outflow.size(); ++g) {
      collided_gain += result.faces[f].inflow[g];
      collided_loss += result.faces[f].outflow[g];
      uncollided_loss += first_collision_->outflow(f, g);
      uncollided_gain += first_collision_->inflow(f, g);
    }
  // The totals: the collided solution plus the traced uncollided flux and its leakage.
  for (std::size_t i = 0; i < result.moments.size() && i < uncollided.size(); ++i)
    result.moments[i] += uncollided[i];
  for (int f = 0; f < 6; ++f)
    for (std::size_t g = 0; g < bins_.count() && g < result.faces[f].outflow.size(); ++g)
      result.faces[f].outflow[g] += first_collision_->outflow(f, g),
          result.faces[f].inflow[g] += first_collision_->inflow(f, g);
  result.first_collision = SolveResult::FirstCollisionCost{
      first_collision_->seconds(),
      first_collision_->rays(),
      first_collision_->targets(),
      first_collision_->boxes(),
      first_collision_->cell_tolerance(),
      first_collision_->point_tolerance(),
      collided_gain > 0.0 ? (collided_gain - collided_loss) / collided_gain : collided_loss,
      uncollided_gain > 0.0 ? (uncollided_gain - uncollided_loss) / uncollided_gain : 0.0};
  if (const rays::BeamDeposition* d = first_collision_->deposition()) {
    result.first_collision->beam_samples = d->samples();
    result.first_collision->beam_quadrature_error = d->estimated_error();
  }
}

}  // namespace ordinate
