#include "solver/core/transport_solver.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <span>
#include <stdexcept>

#include "quadrature/spherical_harmonics.hpp"
#include "solver/core/diffusion_ranks.hpp"
#include "solver/linear/ranks.hpp"
#include "solver/sweep/sweep_kernel.hpp"

namespace ordinate {
TransportSolver::TransportSolver(const TransportProblem& problem, const SolverOptions& options)
    : problem_(problem), options_(options), terms_(problem_, options_) {
  const MaterialFields& m = problem.materials;
  const auto& quad = problem.quadrature;
  const std::size_t nc = m.cells, nd = quad.size();
  shape_ = {m.bins, nd, nc};
  const TermNeeds needs = terms_.needs();
  // sigma_t per [bin][cell], or per [bin][ordinate][cell] where a removal depends on direction.
  sigma_t_stride_ = needs.removal_per_ordinate ? nc : 0;
  sigma_t_.assign(needs.removal_per_ordinate ? shape_.size() : shape_.scalar_size(), 0.0);
  terms_.add_removal(shape_, needs.removal_per_ordinate, sigma_t_);
  if (terms_.has_inflow()) {
    external_inflow_.assign(shape_.size(), 0.0);
    terms_.add_external_inflow(shape_, external_inflow_);
  }

  // Source basis: 1 (isotropic) or the real harmonics, each l >= 1 harmonic shifted by
  // its discrete mean so that sum_d w_d Y_lm(d) = 0 and scattering conserves exactly.
  const Scattering* scattering = terms_.scattering();
  source_terms_ = scattering ? scattering->harmonic_count() : 1;
  const std::size_t S = static_cast<std::size_t>(source_terms_);
  const std::vector<double> harmonics =
      scattering ? scattering->harmonics() : std::vector<double>(nd, 1.0);
  iterate_basis_ = {static_cast<int>(S), static_cast<int>(S), {}, {}};
  output_basis_ = {static_cast<int>(S), kOutputMoments, {}, {}};
  std::vector<double> mean(S, 0.0);
  for (std::size_t d = 0; d < nd; ++d)
    for (std::size_t k = 1; k < S; ++k)
      mean[k] += quad[d].weight * harmonics[d * S + k] / (4.0 * std::numbers::pi);
  for (std::size_t d = 0; d < nd; ++d) {
    const quadrature::Ordinate& o = quad[d];
    for (std::size_t k = 0; k < S; ++k) {
      iterate_basis_.source_basis.push_back(harmonics[d * S + k] - mean[k]);
      iterate_basis_.moment_basis.push_back(o.weight * harmonics[d * S + k]);
    }
    const glm::dvec3 w = o.omega;
    for (double b :
         {1.0, w.x, w.y, w.z, w.x * w.x, w.x * w.y, w.x * w.z, w.y * w.y, w.y * w.z, w.z * w.z})
      output_basis_.moment_basis.push_back(o.weight * b);
  }
  output_basis_.source_basis = iterate_basis_.source_basis;
  output_holds_iterate_ =
      S == 1 &&
      std::all_of(harmonics.begin(), harmonics.end(), [](double h) { return h == 1.0; }) &&
      !(scattering && scattering->directional());
  if (needs.stores_flux) {
    angular_state_.assign(shape_.size(), 0.0);
    // A refracting sweep with no own source and no other bin's inflow reads no inflow
    // rows (inflow_is_zero_): a field fewer to fill, which on a fresh VM costs ~2 ms/MB.
    if (!problem.refraction || needs.couples_bins || terms_.has_inflow())
      angular_inflow_.assign(angular_state_.size(), 0.0);
  }

  threads_ = std::max(1, options.threads);
  plan_ = std::make_unique<SweepPlan>(problem, threads_, needs.couples_bins);
  for (const SweepBatch& batch : plan_->batches())
    batch_bases_.push_back(
        {batch.by_lane(iterate_basis_.source_basis, iterate_basis_.source_terms),
         batch.by_lane(iterate_basis_.moment_basis, iterate_basis_.moment_terms),
         batch.by_lane(output_basis_.moment_basis, output_basis_.moment_terms),
         iterate_basis_.moment_terms >= kTermsByRegister
             ? batch.by_term(iterate_basis_.moment_basis, iterate_basis_.moment_terms)
             : std::vector<double>{},
         batch.by_term(output_basis_.moment_basis, output_basis_.moment_terms)});
  if (problem.refraction) build_refraction();
  build_thread_buffers();
  flux_non_negative_ =
      !problem.time &&
      std::all_of(m.source.begin(), m.source.end(), [](double q) { return q >= 0.0; }) &&
      std::all_of(m.angular_source.begin(), m.angular_source.end(),
                  [](double q) { return q >= 0.0; }) &&
      std::all_of(problem.boundaries.specs().begin(), problem.boundaries.specs().end(),
                  [](const BoundarySpec& b) { return b.radiance >= 0.0 && b.normal_flux >= 0.0; });
  if (problem.ranks) {
    exchange_ = std::make_unique<BlockExchange>(problem, *plan_);
    flux_non_negative_ = !linear::any_over_ranks(!flux_non_negative_);
  }
  if (scattering && options.acceleration != Acceleration::none) {
    const std::vector<double>* time_removal = problem.time ? &problem.time->removal : nullptr;
    diffusion_ = problem.ranks ? make_block_diffusion(options.scheme, problem.grid, m,
                                                      problem.boundaries.specs(), time_removal,
                                                      *problem.ranks)
                               : DiffusionOperator::make(options.scheme, problem.grid, m,
                                                         problem.boundaries.specs(), time_removal);
  }
}

void TransportSolver::build_refraction() {
  // Per batch: the couplings between its lanes, the faces into it from other batches,
  // each bin's in-cell upwind order and (second order in angle) the face ratios.
  const Refraction& refraction = *problem_.refraction;
  const auto& batches = plan_->batches();
  const std::size_t nc = problem_.grid.cell_count(), nb = problem_.bins.count();
  for (const SweepBatch& batch : batches) {
    couplings_.push_back(refraction.couple_within(batch.ordinates));
    crossings_.push_back(refraction.cross_into(batch.ordinates, plan_->batch_of()));
  }
  if (refraction.reconstruction()) build_face_ratios();
  upwind_orders_.resize(nb * batches.size());
  if (plan_->layout().max_lanes() > 65536)
    throw std::invalid_argument("a refracting batch of more than 65,536 ordinates");
  // Threads only where the sorts outweigh waking them.
  const bool worth_threads = nb * problem_.quadrature.size() * nc >= 64 * kParallelUnknowns;
#pragma omp parallel for schedule(dynamic) num_threads(threads_) if (worth_threads)
  for (std::size_t item = 0; item < upwind_orders_.size(); ++item) {
    const std::size_t g = item / batches.size(), b = item % batches.size();
    upwind_orders_[item] =
        sweep::upwind_orders(couplings_[b].direction.data(), batches[b].real_lanes(),
                             refraction.gradient(g), nc, problem_.grid.cells(0));
  }
}

void TransportSolver::build_thread_buffers() {
  const mesh::StructuredGrid& grid = problem_.grid;
  const std::size_t nc = grid.cell_count(), nb = problem_.bins.count();
  const std::size_t lanes = static_cast<std::size_t>(plan_->layout().max_lanes());
  std::size_t widest_face = 0;
  thread_buffers_.resize(static_cast<std::size_t>(threads_));
  for (ThreadBuffers& t : thread_buffers_) {
    t.moments.assign(
        nb * nc * std::max<std::size_t>(static_cast<std::size_t>(source_terms_), kOutputMoments),
        0.0);
    for (int a = 0; a < 3; ++a) {
      const std::size_t n = BoundaryConditions::face_cells(grid, a);
      widest_face = std::max(widest_face, n);
      t.faces[a].assign(n * lanes, 0.0);
    }
    t.face_values.assign(widest_face, 0.0);
    t.scratch.assign(static_cast<std::size_t>(sweep::kScratchPerLane) * lanes, 0.0);
    t.sigma_rows.assign(lanes, nullptr);
    t.source_rows.assign(lanes, nullptr);
    t.flux_rows.assign(lanes, nullptr);
    t.padding_row.assign(nc, 0.0);
    t.repaired.assign(lanes, 0);
    if (problem_.refraction) {
      t.inflow.assign(lanes * nc, 0.0);
      t.row_psi.assign((lanes + sweep::kRowBufferPad) * grid.cells(0), 0.0);
    }
    t.currents = {std::vector<double>(6 * nb, 0.0), std::vector<double>(6 * nb, 0.0)};
    for (int f = 0; f < 2 * grid.dimension() && problem_.wall_maps; ++f)
      for (auto& side : t.face_maps)
        side[static_cast<std::size_t>(f)].assign(nb * BoundaryConditions::face_cells(grid, f / 2),
                                                 0.0);
  }
}

void TransportSolver::build_source(const double* scatter_moments, std::vector<double>& source,
                                   Drive drive) const {
  // q = in-scatter + Q (isotropic emission in term 0; sqrt(4 pi) Q with harmonics).
  if (const Scattering* scattering = terms_.scattering())
    scattering->in_scatter(scatter_moments, source);
  else
    std::fill(source.begin(), source.end(), 0.0);
  if (drive == Drive::full)
    terms_.add_moment_source(shape_, source_terms_,
                             source_terms_ == 1 ? 1.0 : std::sqrt(4.0 * std::numbers::pi), source);
}

SolveResult TransportSolver::solve(const IterationObserver& observer,
                                   const std::vector<double>* initial) {
  const auto t0 = Clock::now();
  const std::size_t nc = problem_.grid.cell_count(), nb = problem_.bins.count();
  const std::size_t S = static_cast<std::size_t>(source_terms_);
  SolveResult result;
  const Scattering* scattering = terms_.scattering();
  result.scattering_kernel = scattering ? scattering->kernel() : "none";
  result.terms = terms_.describe();
  std::vector<double> source(nb * nc * S, 0.0), scatter_moments(nb * nc * S, 0.0);
  const bool warm = initial && initial->size() == scatter_moments.size();
  if (warm) scatter_moments = *initial;
  output_swept_ = false;
  // Iterate only where a term says one sweep is not exact (scattering, refraction, the
  // frequency shift) or faces are lagged. A direction-dependent sigma_a stores psi for
  // its balance but couples nothing: one sweep is exact.
  const bool iterate = terms_.needs().iterates || problem_.boundaries.lagged();
  // Photons emitted into a medium that neither absorbs nor lets them out accumulate
  // forever: there is no steady state, and iterating would only grow the answer.
  const bool closed =
      problem_.boundaries.closed() && !problem_.materials.any_absorption() && !problem_.time;
  if (closed && problem_.materials.any_source()) {
    result.method = "none";
    result.diagnosis =
        "no steady state: sigma_a = 0 everywhere and every face is reflective or periodic, so "
        "emitted "
        "photons can never be removed";
  } else if (!iterate) {
    result.method = "single sweep";
    result.converged = true;
  } else if (!face_ratios_.empty() && options_.acceleration != Acceleration::none) {
    // Second order in angle: its limiter makes the sweep nonlinear, which GMRES's operator
    // must not be.
    anderson_solve(scatter_moments, diffusion_ != nullptr && scattering, result, observer, t0);
  } else if (options_.acceleration == Acceleration::gmres ||
             (options_.acceleration == Acceleration::automatic && scattering)) {
    krylov_solve(scatter_moments, result, observer, t0, warm);
  } else {
    // Without scattering, "auto" starts with Gauss-Seidel sweeps (often a handful) and
    // hands over to GMRES, warm, when the measured rate says they would need many more.
    const bool may_switch = options_.acceleration == Acceleration::automatic && !scattering;
    Handover handover;
    const bool switched =
        source_iteration(scatter_moments, options_.acceleration == Acceleration::dsa && scattering,
                         result, observer, t0, may_switch, may_switch ? &handover : nullptr);
    if (switched) krylov_solve(scatter_moments, result, observer, t0, true, &handover);
  }
  project_non_negative(scatter_moments);
  // Output sweep: one more transport sweep from the last source, accumulating the full
  // set of moments (G, F, P) and the face currents that the balance uses — unless the
  // iteration's converged sweep did so already (source_iteration).
  build_source(scatter_moments.data(), source, Drive::full);
  if (iterate) result.scatter_moments = std::move(scatter_moments);  // not needed here any more
  if (!output_swept_) sweep(output_basis_, source, result.moments, Drive::full, result);
  if (!angular_state_.empty() && problem_.time && problem_.time->angular_flux)
    *problem_.time->angular_flux = angular_state_;
  std::string where = non_finite(result.moments, kOutputMoments, source);
  if (problem_.ranks && linear::any_over_ranks(!where.empty()) && where.empty())
    where = "a cell of another rank";
  if (!where.empty() && (result.converged || result.diagnosis.empty())) {
    result.converged = false;
    result.diagnosis =
        "the solution is not finite (NaN or overflow) at " + where + " (method " + result.method +
        ", " + std::to_string(result.iterations) +
        " iterations); check the deck's sources, coefficients and time step for extreme values";
  }
  if (const Absorption* absorption = terms_.absorption())
    result.absorption =
        absorption->absorbed(angular_state_, problem_.quadrature, problem_.grid.cell_volume());
  if (!terms_.registered().empty()) {
    std::vector<double> incident(shape_.bins * shape_.cells);
    for (std::size_t gc = 0; gc < incident.size(); ++gc)
      incident[gc] = result.moments[gc * kOutputMoments + kG];
    for (const auto& [index, term] : terms_.registered())
      result.registered_loss[index] =
          term->removed_photons(shape_, incident, problem_.grid.cell_volume());
  }
  return result;
}

void TransportSolver::project_non_negative(std::vector<double>& moments) const {
  if (!flux_non_negative_) return;
  const std::size_t S = static_cast<std::size_t>(source_terms_);
  for (std::size_t gc = 0; gc < moments.size() / S; ++gc)
    moments[gc * S] = std::max(moments[gc * S], 0.0);
}

}  // namespace ordinate
