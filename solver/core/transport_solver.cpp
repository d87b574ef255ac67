#include "solver/core/transport_solver.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <span>
#include <stdexcept>

#include "quadrature/spherical_harmonics.hpp"
#include "solver/core/sweep_kernel.hpp"

namespace ordinate {
namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

TransportSolver::TransportSolver(const TransportProblem& problem, const SolverOptions& options)
    : problem_(problem), options_(options) {
  const MaterialFields& m = problem.materials;
  // sigma_t per [bin][cell], or per [bin][ordinate][cell] with direction-dependent absorption.
  const std::size_t nc = m.cells, nd_all = problem.quadrature.size();
  const bool per_ordinate = !m.sigma_a_angular.empty() || !m.sigma_s_angular.empty();
  sigma_t_stride_ = per_ordinate ? nc : 0;
  sigma_t_.resize(per_ordinate ? m.bins * nd_all * nc : m.sigma_a.size());
  for (std::size_t i = 0; i < sigma_t_.size(); ++i) {
    const std::size_t gc = per_ordinate ? (i / (nd_all * nc)) * nc + i % nc : i;
    const double a = m.sigma_a_angular.empty() ? m.sigma_a[gc] : m.sigma_a_angular[i];
    const double s = m.sigma_s_angular.empty() ? m.sigma_s[gc] : m.sigma_s_angular[i];
    sigma_t_[i] = a + s + (problem.time ? problem.time->removal[gc] : 0.0);
  }
  angular_source_ = problem.time ? &problem.time->source : m.angular_source.empty() ? nullptr : &m.angular_source;
  scattering_ = m.any_scattering();
  scatter_order_ = scattering_ && m.any_anisotropy() ? options.scattering_order : 0;
  // Keep the harmonics the quadrature resolves: |m| < n_phi / 2 (higher azimuthal orders
  // alias on n_phi points) and l < n_mu (Gauss-Legendre integrates Y_l Y_l' exactly up
  // to degree 2 n_mu - 1). A slab with mu along its axis keeps only m = 0.
  const auto& q = problem.quadrature;
  for (int k = 0; k < quadrature::harmonic_count(scatter_order_); ++k) {
    const int l = quadrature::harmonic_degree(k), order = std::abs(k - l * l - l);
    if (k == 0 || (order < q.n_phi() / 2 && l < q.n_mu())) kept_harmonics_.push_back(k);
  }
  scatter_terms_ = static_cast<int>(kept_harmonics_.size());
  if (scatter_order_ > kMaxScatteringOrder)
    throw std::invalid_argument("scattering_order above " + std::to_string(kMaxScatteringOrder) + " is not available");
  for (int k : kept_harmonics_) harmonic_degrees_.push_back(quadrature::harmonic_degree(k));
  redistribution_ = options.redistribution;
  if (!redistribution_.empty() && scatter_order_ > 0)
    throw std::invalid_argument("inelastic redistribution with a Henyey-Greenstein phase is not available in this "
                                "version: use an isotropic phase");

  // Source basis: 1 (isotropic) or the real harmonics, each l >= 1 harmonic shifted by
  // its discrete mean so that sum_d w_d Y_lm(d) = 0 and scattering conserves exactly.
  const auto& quad = problem.quadrature;
  const std::size_t nd = quad.size(), S = static_cast<std::size_t>(scatter_terms_);
  iterate_terms_ = {static_cast<int>(S), static_cast<int>(S), {}, {}};
  output_terms_ = {static_cast<int>(S), kOutputMoments, {}, {}};
  std::vector<double> mean(S, 0.0);
  std::vector<std::vector<double>> harmonics(nd);
  for (std::size_t d = 0; d < nd; ++d) {
    if (S == 1) {
      harmonics[d] = {1.0};
    } else {
      const auto all = quadrature::real_spherical_harmonics(scatter_order_, quad[d].mu, quad[d].phi);
      for (int k : kept_harmonics_) harmonics[d].push_back(all[k]);
    }
    for (std::size_t k = 1; k < S; ++k) mean[k] += quad[d].weight * harmonics[d][k] / (4.0 * std::numbers::pi);
  }
  for (std::size_t d = 0; d < nd; ++d) {
    const quadrature::Ordinate& o = quad[d];
    for (std::size_t k = 0; k < S; ++k) {
      iterate_terms_.source_basis.push_back(harmonics[d][k] - mean[k]);
      iterate_terms_.moment_basis.push_back(o.weight * harmonics[d][k]);
    }
    const glm::dvec3 w = o.omega;
    for (double b : {1.0, w.x, w.y, w.z, w.x * w.x, w.x * w.y, w.x * w.z, w.y * w.y, w.y * w.z, w.z * w.z})
      output_terms_.moment_basis.push_back(o.weight * b);
  }
  output_terms_.source_basis = iterate_terms_.source_basis;
  // The whole angular flux is kept where directions or bins couple, and where absorption
  // depends on the direction (its balance needs psi itself).
  if (problem.refraction || (problem.time && problem.time->shifts()) || sigma_t_stride_) {
    angular_state_.assign(m.bins * quad.size() * m.cells, 0.0);
    angular_inflow_.assign(angular_state_.size(), 0.0);
  }
  // Batches: split each direction group so that every thread has a (bin, batch) item
  // even in the smallest stage.
  threads_ = std::max(1, options.threads);
  const auto& stages = problem.boundaries.sweep_stages();
  std::size_t smallest = quad.size();
  for (const auto& stage : stages) smallest = std::min(smallest, stage.size());
  const std::size_t per_stage = std::max<std::size_t>(1, smallest * m.bins);
  // A refracting batch solves the angular coupling between its lanes cell by cell, so
  // it is kept whole: splitting it would lag that coupling by a sweep.
  const int chunks = problem.refraction ? 1 : static_cast<int>((static_cast<std::size_t>(threads_) + per_stage - 1) / per_stage);
  layout_ = std::make_unique<SweepLayout>(problem.grid, quad, problem.boundaries.sweep_groups(), stages, chunks);
  for (const SweepBatch& batch : layout_->batches())
    batch_bases_.push_back({batch.by_lane(iterate_terms_.source_basis, iterate_terms_.source_terms),
                            batch.by_lane(iterate_terms_.moment_basis, iterate_terms_.moment_terms),
                            batch.by_lane(output_terms_.moment_basis, output_terms_.moment_terms)});
  if (problem.refraction) {
    batch_of_.assign(quad.size(), -1);
    for (std::size_t b = 0; b < layout_->batches().size(); ++b) {
      couplings_.push_back(problem.refraction->couple_within(layout_->batches()[b].ordinates));
      for (std::size_t d : layout_->batches()[b].ordinates) batch_of_[d] = static_cast<int>(b);
    }
  }
  // Sweep order: the layout's stages; with refraction each stage is split further into
  // colours of batches that share no direction face, swept one colour after another so
  // that a batch reads this sweep's psi from the colours before it (Gauss-Seidel across
  // batches), while the batches of one colour run concurrently without a race.
  for (const auto& stage : layout_->stages()) {
    if (!problem.refraction) {
      stages_.push_back(stage);
      continue;
    }
    std::vector<std::vector<std::size_t>> colours;
    for (std::size_t b : stage) {
      std::size_t c = 0;
      while (c < colours.size() && std::any_of(colours[c].begin(), colours[c].end(), [&](std::size_t other) {
               return problem.refraction->couples(batch_of_, static_cast<int>(b), static_cast<int>(other));
             }))
        ++c;
      if (c == colours.size()) colours.emplace_back();
      colours[c].push_back(b);
    }
    stages_.insert(stages_.end(), colours.begin(), colours.end());
  }
  const std::size_t lanes = static_cast<std::size_t>(layout_->max_lanes());
  std::size_t widest_face = 0;
  thread_buffers_.resize(static_cast<std::size_t>(threads_));
  for (ThreadBuffers& t : thread_buffers_) {
    t.moments.assign(m.bins * nc * std::max<std::size_t>(S, kOutputMoments), 0.0);
    for (int a = 0; a < 3; ++a) {
      const std::size_t n = BoundaryConditions::face_cells(problem.grid, a);
      widest_face = std::max(widest_face, n);
      t.faces[a].assign(n * lanes, 0.0);
    }
    t.face_values.assign(widest_face, 0.0);
    t.scratch.assign(10 * lanes, 0.0);
    t.sigma_rows.assign(lanes, nullptr);
    t.source_rows.assign(lanes, nullptr);
    t.flux_rows.assign(lanes, nullptr);
    t.padding_row.assign(nc, 0.0);
    t.removal_rows.assign(lanes, nullptr);
    t.order.assign(2 * lanes, 0);
    if (problem.refraction) {
      t.inflow.assign(lanes * nc, 0.0);
      t.inflow_rows.assign(lanes, nullptr);
    }
    t.currents = {std::vector<double>(6 * m.bins, 0.0), std::vector<double>(6 * m.bins, 0.0)};
  }
  if (scattering_ && options.acceleration != Acceleration::none)
    diffusion_ = std::make_unique<DiffusionOperator>(problem.grid, m, problem.boundaries.specs(),
                                                     problem.time ? &problem.time->removal : nullptr);
}

void TransportSolver::build_source(const double* scatter_moments, std::vector<double>& source,
                                   Drive drive) const {
  // q = Q + sigma_s sum_lm g^l Y_lm phi_lm; isotropic: q = Q + sigma_s G / (4 pi).
  const MaterialFields& m = problem_.materials;
  const std::size_t nc = m.cells, S = static_cast<std::size_t>(scatter_terms_);
  const double sqrt4pi = std::sqrt(4.0 * std::numbers::pi);
  const double external = drive == Drive::full ? 1.0 : 0.0;
#pragma omp parallel for schedule(static)
  for (std::size_t gc = 0; gc < m.bins * nc; ++gc) {
    const std::size_t c = gc % nc;
    const double Q = external * m.source[gc], ss = m.sigma_s[gc];
    if (S == 1 && !redistribution_.empty()) {
      // Inelastic: sum_g' (nu_g / nu_g') P[g'][g] sigma_s,g' G_g' / (4 pi); photons are
      // conserved, the radiance (energy) picks up nu_g / nu_g'.
      const std::size_t g = gc / nc;
      double in = 0.0;
      for (std::size_t from = 0; from < m.bins; ++from)
        in += redistribution_[from * m.bins + g] * problem_.bins.center(g) / problem_.bins.center(from) *
              m.sigma_s[from * nc + c] * scatter_moments[from * nc + c];
      source[gc] = Q + in / (4.0 * std::numbers::pi);
      continue;
    }
    if (S == 1) {
      source[gc] = Q + (scattering_ ? ss * scatter_moments[gc] / (4.0 * std::numbers::pi) : 0.0);
      continue;
    }
    // Henyey-Greenstein: the degree-l harmonics scatter with g^l.
    double power[kMaxScatteringOrder + 1];
    power[0] = 1.0;
    for (int l = 1; l <= scatter_order_; ++l) power[l] = power[l - 1] * m.hg_g[c];
    double* out = source.data() + gc * S;
    const double* phi = scatter_moments + gc * S;
    for (std::size_t k = 0; k < S; ++k) out[k] = ss * power[harmonic_degrees_[k]] * phi[k];
    out[0] += Q * sqrt4pi;
  }
}

void TransportSolver::sweep(const AngularTerms& terms, const std::vector<double>& source, std::vector<double>& moments,
                            Drive drive, SolveResult& result, Linearity linearity) {
  const auto t0 = Clock::now();
  const mesh::StructuredGrid& grid = problem_.grid;
  const auto& quad = problem_.quadrature;
  const std::size_t nc = grid.cell_count(), nb = problem_.bins.count(), nd = quad.size();
  const int dim = grid.dimension();
  const std::size_t K = static_cast<std::size_t>(terms.moment_terms), S = static_cast<std::size_t>(terms.source_terms);
  const bool output = &terms == &output_terms_;
  const sweep::Block block{grid.cells(0), grid.cells(1), grid.cells(2), grid.spacing(0), grid.spacing(1), grid.spacing(2)};
  const bool store_flux = problem_.time && problem_.time->angular_flux && output;
  const Refraction* refraction = problem_.refraction;
  const bool coupled = !angular_state_.empty();
  if (coupled) {
    // Inflow from neighbouring bins (frequency shift), from the previous sweep's psi.
    // Refraction's inflow from other batches is gathered batch by batch in the sweep.
    std::fill(angular_inflow_.begin(), angular_inflow_.end(), 0.0);
    if (problem_.time && problem_.time->shifts()) {
      const auto& above = problem_.time->gain_from_above;
      const auto& below = problem_.time->gain_from_below;
#pragma omp parallel for schedule(static) num_threads(threads_)
      for (std::size_t gd = 0; gd < nb * nd; ++gd) {
        const std::size_t g = gd / nd;
        double* out = angular_inflow_.data() + gd * nc;
        if (g + 1 < nb) {
          const double* from = angular_state_.data() + (gd + nd) * nc;
          for (std::size_t c = 0; c < nc; ++c) out[c] += above[g * nc + c] * from[c];
        }
        if (g > 0) {
          const double* from = angular_state_.data() + (gd - nd) * nc;
          for (std::size_t c = 0; c < nc; ++c) out[c] += below[g * nc + c] * from[c];
        }
      }
    }
    if (angular_source_ && drive == Drive::full)
      for (std::size_t i = 0; i < angular_inflow_.size(); ++i) angular_inflow_[i] += (*angular_source_)[i];
  }
  // The per-ordinate rows a lane reads: its own source (the couplings' inflow, or the
  // emission and time history) and its sigma_t where absorption depends on direction.
  const double* own_source = coupled ? angular_inflow_.data()
                             : angular_source_ && drive == Drive::full ? angular_source_->data()
                                                                       : nullptr;
  double* flux_out = coupled ? angular_state_.data() : store_flux ? problem_.time->angular_flux->data() : nullptr;
  // sigma_t per ordinate implies a stored psi, hence coupled and an own source row.
  const bool directional = own_source != nullptr;

  for (auto& t : thread_buffers_) {
    std::fill(t.moments.begin(), t.moments.begin() + static_cast<std::ptrdiff_t>(nb * nc * K), 0.0);
    for (auto& c : t.currents) std::fill(c.begin(), c.end(), 0.0);
    t.fixups = 0;
  }
  const auto& batches = layout_->batches();
  for (const auto& stage : stages_) {
    const std::size_t items = stage.size() * nb;
#pragma omp parallel num_threads(threads_)
    {
      ThreadBuffers& tb = thread_buffers_[static_cast<std::size_t>(omp_get_thread_num())];
      // Static: every (bin, batch) costs about the same, and a fixed assignment makes the
      // per-thread sums, hence the results, reproducible run to run.
#pragma omp for schedule(static)
      for (std::size_t item = 0; item < items; ++item) {
        const std::size_t g = item / stage.size(), b = stage[item % stage.size()];
        const SweepBatch& batch = batches[b];
        const int L = batch.lanes(), real = batch.real_lanes();
        for (int a = 0; a < dim; ++a) {
          const int f = 2 * a + (batch.positive[a] ? 0 : 1);
          const std::size_t n = BoundaryConditions::face_cells(grid, a);
          const std::span<double> values(tb.face_values.data(), n);
          for (int l = real; l < L; ++l)  // padding lanes enter empty and stay so
            for (std::size_t i = 0; i < n; ++i) tb.faces[a][SweepLayout::face_index(i, l, L)] = 0.0;
          for (int l = 0; l < real; ++l) {
            const std::size_t d = batch.ordinates[l];
            problem_.boundaries.inflow(f, g, d, values, drive == Drive::homogeneous);
            double sum = 0.0;
            for (std::size_t i = 0; i < n; ++i) {
              tb.faces[a][SweepLayout::face_index(i, l, L)] = values[i];
              sum += values[i];
            }
            tb.currents[0][f * nb + g] += quad[d].weight * std::abs(quad[d].omega[a]) * grid.face_area(a) * sum;
          }
        }
        if (refraction) {
          sweep_refractive(b, g, output, source, tb, linearity);
        } else {
          sweep::BatchSweep job;
          job.lanes = L;
          for (int a = 0; a < 3; ++a) {
            job.positive[a] = batch.positive[a];
            job.coefficient[a] = batch.coefficient[a].data();
          }
          job.sigma_t = sigma_t_.data() + g * nc;
          job.source = source.data() + g * nc * S;
          job.source_basis = batch_bases_[b].source.data();
          job.source_terms = static_cast<int>(S);
          job.moments = tb.moments.data() + g * nc * K;
          job.moment_basis = output ? batch_bases_[b].output_moments.data() : batch_bases_[b].iterate_moments.data();
          job.moment_terms = static_cast<int>(K);
          job.x_face = tb.faces[0].data();
          job.y_face = tb.faces[1].data();
          job.z_face = tb.faces[2].data();
          job.scratch = tb.scratch.data();
          if (directional) {
            for (int l = 0; l < L; ++l) {  // padding reads lane 0's rows
              const std::size_t row = phase_index(g, batch.ordinates[l < real ? l : 0], 0, nd, nc);
              tb.sigma_rows[l] = sigma_t_stride_ ? sigma_t_.data() + row : sigma_t_.data() + g * nc;
              tb.source_rows[l] = own_source + row;
            }
            job.sigma_t_of = tb.sigma_rows.data();
            job.angular_source = tb.source_rows.data();
          }
          if (flux_out) {
            for (int l = 0; l < L; ++l)  // padding writes to a row of its own
              tb.flux_rows[l] = l < real ? flux_out + phase_index(g, batch.ordinates[l], 0, nd, nc) : tb.padding_row.data();
            job.angular_flux = tb.flux_rows.data();
          }
          tb.fixups += sweep::sweep_batch(block, job, dim, options_.scheme,
                                          linearity == Linearity::linear ? sweep::Fixup::off : sweep::Fixup::on)
                           .negative_fixups;
        }
        for (int a = 0; a < dim; ++a) {
          const int f = 2 * a + (batch.positive[a] ? 1 : 0);
          const std::size_t n = BoundaryConditions::face_cells(grid, a);
          const std::span<double> values(tb.face_values.data(), n);
          for (int l = 0; l < real; ++l) {
            const std::size_t d = batch.ordinates[l];
            double sum = 0.0;
            for (std::size_t i = 0; i < n; ++i) {
              values[i] = tb.faces[a][SweepLayout::face_index(i, l, L)];
              sum += values[i];
            }
            tb.currents[1][f * nb + g] += quad[d].weight * std::abs(quad[d].omega[a]) * grid.face_area(a) * sum;
            problem_.boundaries.record_outflow(f, g, d, values);
          }
        }
      }
    }
  }

  moments.assign(nb * nc * K, 0.0);
  for (const auto& t : thread_buffers_)
    for (std::size_t i = 0; i < moments.size(); ++i) moments[i] += t.moments[i];
  for (int f = 0; f < 6; ++f) {
    result.faces[f].inflow.assign(nb, 0.0);
    result.faces[f].outflow.assign(nb, 0.0);
    for (const auto& t : thread_buffers_)
      for (std::size_t g = 0; g < nb; ++g) {
        result.faces[f].inflow[g] += t.currents[0][f * nb + g];
        result.faces[f].outflow[g] += t.currents[1][f * nb + g];
      }
  }
  result.negative_fixups = 0;
  for (const auto& t : thread_buffers_) result.negative_fixups += t.fixups;
  // Direction-dependent scattering: the isotropic in-scatter needs sum_d w sigma_s(d) psi_d,
  // which the iterate's moment G cannot give; replace it by that sum / mean sigma_s, so the
  // source sigma_s G / 4 pi of build_source is the in-scatter exactly.
  const MaterialFields& mats = problem_.materials;
  if (!mats.sigma_s_angular.empty() && K == S && S == 1) {
    for (std::size_t gc = 0; gc < nb * nc; ++gc) moments[gc] = 0.0;
    for (std::size_t i = 0; i < angular_state_.size(); ++i) {
      const std::size_t g = i / (nd * nc), d = (i / nc) % nd, c = i % nc;
      moments[g * nc + c] += quad[d].weight * mats.sigma_s_angular[i] * angular_state_[i];
    }
    for (std::size_t gc = 0; gc < nb * nc; ++gc) moments[gc] = mats.sigma_s[gc] > 0.0 ? moments[gc] / mats.sigma_s[gc] : 0.0;
  }
  result.sweeps += 1;
  result.sweep_seconds += seconds_since(t0);
}

void TransportSolver::sweep_refractive(std::size_t b, std::size_t g, bool output, const std::vector<double>& source,
                                       ThreadBuffers& tb, Linearity linearity) {
  const mesh::StructuredGrid& grid = problem_.grid;
  const std::size_t nc = grid.cell_count(), nd = problem_.quadrature.size();
  const SweepBatch& batch = layout_->batches()[b];
  const Refraction::BatchCoupling& coupling = couplings_[b];
  const int L = batch.lanes(), real = batch.real_lanes();
  const int S = iterate_terms_.source_terms, K = output ? output_terms_.moment_terms : iterate_terms_.moment_terms;
  // Inflow from other batches, read from the freshest psi: batches of an earlier colour
  // (or stage) were swept in this sweep already, the others in the previous one.
  for (int l = 0; l < real; ++l) {
    const std::size_t row = phase_index(g, batch.ordinates[l], 0, nd, nc);
    double* inflow = tb.inflow.data() + static_cast<std::size_t>(l) * nc;
    std::copy_n(angular_inflow_.data() + row, nc, inflow);
    tb.inflow_rows[l] = inflow;
  }
  problem_.refraction->batch_inflow(g, angular_state_.data() + g * nd * nc, batch.ordinates, batch_of_,
                                    tb.inflow_rows.data());
  for (int l = 0; l < real; ++l) {
    const std::size_t row = phase_index(g, batch.ordinates[l], 0, nd, nc);
    tb.sigma_rows[l] = sigma_t_.data() + (sigma_t_stride_ ? row : g * nc);
    tb.source_rows[l] = tb.inflow_rows[l];
    tb.removal_rows[l] = problem_.refraction->removal(g, batch.ordinates[l]);
    tb.flux_rows[l] = angular_state_.data() + row;
  }
  sweep::RefractiveBatch job;
  job.lanes = real;
  job.stride = L;
  for (int a = 0; a < 3; ++a) {
    job.positive[a] = batch.positive[a];
    job.coefficient[a] = batch.coefficient[a].data();
  }
  job.sigma_t_of = tb.sigma_rows.data();
  job.source = source.data() + g * nc * static_cast<std::size_t>(S);
  job.source_basis = batch_bases_[b].source.data();
  job.source_terms = S;
  job.inflow = tb.source_rows.data();
  job.removal = tb.removal_rows.data();
  job.psi = tb.flux_rows.data();
  job.moments = tb.moments.data() + g * nc * static_cast<std::size_t>(K);
  job.moment_basis = output ? batch_bases_[b].output_moments.data() : batch_bases_[b].iterate_moments.data();
  job.moment_terms = K;
  job.x_face = tb.faces[0].data();
  job.y_face = tb.faces[1].data();
  job.z_face = tb.faces[2].data();
  problem_.refraction->describe(g, job);
  job.direction = coupling.direction.data();
  job.coupling_begin = coupling.begin.data();
  job.coupling = coupling.into.data();
  job.order = tb.order.data();
  job.repaired = tb.order.data() + L;
  job.key = tb.scratch.data();
  job.numerator = job.key + L;
  job.denominator = job.numerator + L;
  job.source_of = job.denominator + L;
  job.cell_psi = job.source_of + L;
  tb.fixups += sweep::sweep_batch_refractive({grid.cells(0), grid.cells(1), grid.cells(2), grid.spacing(0),
                                              grid.spacing(1), grid.spacing(2)},
                                             job, grid.dimension(), options_.scheme,
                                             linearity == Linearity::linear ? sweep::Fixup::off : sweep::Fixup::on)
                   .negative_fixups;
}

SolveResult TransportSolver::solve(const IterationObserver& observer) {
  const auto t0 = Clock::now();
  const std::size_t nc = problem_.grid.cell_count(), nb = problem_.bins.count();
  const std::size_t S = static_cast<std::size_t>(scatter_terms_);
  SolveResult result;
  result.scattering_kernel = !scattering_ ? "none"
                             : scatter_order_ == 0 ? "isotropic"
                                                   : "P" + std::to_string(scatter_order_) + " Henyey-Greenstein";
  std::vector<double> source(nb * nc * S, 0.0), scatter_moments(nb * nc * S, 0.0);
  // Iterate only where something couples the unknowns: scattering, lagged faces,
  // directions (refraction) or bins (frequency shift). A direction-dependent sigma_a
  // stores psi for its balance but couples nothing: one sweep is exact.
  const bool shifts = problem_.time && problem_.time->shifts();
  const bool iterate = scattering_ || problem_.boundaries.lagged() || problem_.refraction || shifts;
  // Photons emitted into a medium that neither absorbs nor lets them out accumulate
  // forever: there is no steady state, and iterating would only grow the answer.
  const bool closed = problem_.boundaries.closed() && !problem_.materials.any_absorption() && !problem_.time;
  if (closed && problem_.materials.any_source()) {
    result.method = "none";
    result.diagnosis = "no steady state: sigma_a = 0 everywhere and every face is reflective or periodic, so emitted "
                       "photons can never be removed";
  } else if (!iterate) {
    result.method = "single sweep";
    result.converged = true;
  } else if (options_.acceleration == Acceleration::gmres ||
             (options_.acceleration == Acceleration::automatic && scattering_)) {
    krylov_solve(scatter_moments, result, observer, t0);
  } else {
    // Without scattering, "auto" starts with Gauss-Seidel sweeps (often a handful) and
    // hands over to GMRES, warm, when the measured rate says they would need many more.
    const bool may_switch = options_.acceleration == Acceleration::automatic && !scattering_;
    const bool switched = source_iteration(scatter_moments, options_.acceleration == Acceleration::dsa && scattering_,
                                           result, observer, t0, may_switch);
    if (switched) krylov_solve(scatter_moments, result, observer, t0, true);
  }
  // Output sweep: one more transport sweep from the last source, accumulating the full
  // set of moments (G, F, P) and the face currents that the balance uses.
  build_source(scatter_moments.data(), source, Drive::full);
  sweep(output_terms_, source, result.moments, Drive::full, result);
  if (!angular_state_.empty() && problem_.time && problem_.time->angular_flux) *problem_.time->angular_flux = angular_state_;
  const MaterialFields& m = problem_.materials;
  if (!m.sigma_a_angular.empty()) {  // absorption = sum V w_d sigma_a(d) psi_d
    const auto& quad = problem_.quadrature;
    double absorbed = 0.0;
    for (std::size_t i = 0; i < angular_state_.size(); ++i)
      absorbed += quad[(i / nc) % quad.size()].weight * m.sigma_a_angular[i] * angular_state_[i];
    result.absorption = absorbed * problem_.grid.cell_volume();
  }
  return result;
}

}  // namespace ordinate
