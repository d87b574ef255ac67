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
namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

TransportSolver::TransportSolver(const TransportProblem& problem, const SolverOptions& options)
    : problem_(problem), options_(options), terms_(problem_, options_) {
  const MaterialFields& m = problem.materials;
  const auto& quad = problem.quadrature;
  const std::size_t nc = m.cells, nd = quad.size();
  shape_ = {m.bins, nd, nc};
  const TermNeeds needs = terms_.needs();
  // sigma_t per [bin][cell], or per [bin][ordinate][cell] where a removal depends on direction.
  sigma_t_stride_ = needs.removal_per_ordinate ? nc : 0;
  sigma_t_.assign(needs.removal_per_ordinate ? m.bins * nd * nc : m.bins * nc, 0.0);
  terms_.add_removal(shape_, needs.removal_per_ordinate, sigma_t_);
  if (terms_.has_inflow()) {
    external_inflow_.assign(m.bins * nd * nc, 0.0);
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
    angular_state_.assign(m.bins * nd * nc, 0.0);
    // A refracting sweep with no own source and no other bin's inflow reads no inflow
    // rows (inflow_is_zero_): a field fewer to fill, which on a fresh VM costs ~2 ms/MB.
    if (!problem.refraction || needs.couples_bins || terms_.has_inflow())
      angular_inflow_.assign(angular_state_.size(), 0.0);
  }

  // Batches: split each direction group so that every thread has a (bin, batch) item
  // even in the smallest stage.
  threads_ = std::max(1, options.threads);
  const auto& stages =
      problem.ranks ? problem.ranks->sweep_stages : problem.boundaries.sweep_stages();
  std::size_t smallest = quad.size();
  for (const auto& stage : stages) smallest = std::min(smallest, stage.size());
  // Bins coupled through psi sweep one at a time (see sweep), so only batches share out.
  const std::size_t per_stage =
      std::max<std::size_t>(1, smallest * (needs.couples_bins ? 1 : m.bins));
  // A refracting batch solves the angular coupling between its lanes cell by cell, so
  // it is kept whole: splitting it would lag that coupling by a sweep.
  const int chunks =
      problem.refraction
          ? 1
          : static_cast<int>((static_cast<std::size_t>(threads_) + per_stage - 1) / per_stage);
  layout_ = std::make_unique<SweepLayout>(
      problem.grid, quad,
      problem.ranks ? problem.ranks->sweep_groups : problem.boundaries.sweep_groups(), stages,
      chunks);
  for (const SweepBatch& batch : layout_->batches())
    batch_bases_.push_back(
        {batch.by_lane(iterate_basis_.source_basis, iterate_basis_.source_terms),
         batch.by_lane(iterate_basis_.moment_basis, iterate_basis_.moment_terms),
         batch.by_lane(output_basis_.moment_basis, output_basis_.moment_terms),
         iterate_basis_.moment_terms >= kTermsByRegister
             ? batch.by_term(iterate_basis_.moment_basis, iterate_basis_.moment_terms)
             : std::vector<double>{},
         batch.by_term(output_basis_.moment_basis, output_basis_.moment_terms)});
  if (problem.refraction) {
    const std::size_t batches = layout_->batches().size();
    batch_of_.assign(quad.size(), -1);
    for (std::size_t b = 0; b < batches; ++b) {
      couplings_.push_back(problem.refraction->couple_within(layout_->batches()[b].ordinates));
      for (std::size_t d : layout_->batches()[b].ordinates) batch_of_[d] = static_cast<int>(b);
    }
    for (std::size_t b = 0; b < batches; ++b)
      crossings_.push_back(
          problem.refraction->cross_into(layout_->batches()[b].ordinates, batch_of_));
    if (problem.refraction->reconstruction()) build_face_ratios();
    upwind_orders_.resize(m.bins * batches);
    if (layout_->max_lanes() > 65536)
      throw std::invalid_argument("a refracting batch of more than 65,536 ordinates");
    // Threads only where the sorts outweigh waking them (5-8 ms on this machine kind).
    const bool worth_threads = m.bins * nd * nc >= 64 * kParallelUnknowns;
#pragma omp parallel for schedule(dynamic) num_threads(threads_) if (worth_threads)
    for (std::size_t item = 0; item < upwind_orders_.size(); ++item) {
      const std::size_t g = item / batches, b = item % batches;
      upwind_orders_[item] =
          sweep::upwind_orders(couplings_[b].direction.data(), layout_->batches()[b].real_lanes(),
                               problem.refraction->gradient(g), nc, problem.grid.cells(0));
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
      while (c < colours.size() &&
             std::any_of(colours[c].begin(), colours[c].end(), [&](std::size_t other) {
               return problem.refraction->couples(batch_of_, static_cast<int>(b),
                                                  static_cast<int>(other));
             }))
        ++c;
      if (c == colours.size()) colours.emplace_back();
      colours[c].push_back(b);
    }
    stages_.insert(stages_.end(), colours.begin(), colours.end());
  }
  for (const auto& stage : stages_) stage_groups_.push_back(interface_groups(stage));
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
    t.scratch.assign(static_cast<std::size_t>(sweep::kScratchPerLane) * lanes, 0.0);
    t.sigma_rows.assign(lanes, nullptr);
    t.source_rows.assign(lanes, nullptr);
    t.flux_rows.assign(lanes, nullptr);
    t.padding_row.assign(nc, 0.0);
    t.repaired.assign(lanes, 0);
    if (problem.refraction) {
      t.inflow.assign(lanes * nc, 0.0);
      t.row_psi.assign((lanes + sweep::kRowBufferPad) * problem.grid.cells(0), 0.0);
    }
    t.currents = {std::vector<double>(6 * m.bins, 0.0), std::vector<double>(6 * m.bins, 0.0)};
  }
  flux_non_negative_ =
      !problem.time &&
      std::all_of(m.source.begin(), m.source.end(), [](double q) { return q >= 0.0; }) &&
      std::all_of(m.angular_source.begin(), m.angular_source.end(),
                  [](double q) { return q >= 0.0; }) &&
      std::all_of(problem.boundaries.specs().begin(), problem.boundaries.specs().end(),
                  [](const BoundarySpec& b) { return b.radiance >= 0.0 && b.normal_flux >= 0.0; });
  // A block of a distributed run: each face across ranks gets its exchange buffers.
  for (int f = 0; problem.ranks && f < 2 * problem.grid.dimension(); ++f) {
    const std::size_t n = m.bins * nd * BoundaryConditions::face_cells(problem.grid, f / 2);
    if (problem.ranks->interface(f)) {
      interface_inflow_[static_cast<std::size_t>(f)].assign(n, 0.0);
      interface_outflow_[static_cast<std::size_t>(f)].assign(n, 0.0);
    } else if (problem.ranks->wrapped(f)) {
      wrap_outflow_[static_cast<std::size_t>(f)].assign(n, 0.0);
    }
  }
  if (problem.ranks) {
    flux_non_negative_ = !linear::any_over_ranks(!flux_non_negative_);
    // The same pipeline on every rank: from the widest rank's threads and largest block.
    widest_threads_ = static_cast<std::size_t>(linear::max_over_ranks(threads_));
    largest_block_cells_ =
        static_cast<std::size_t>(linear::max_over_ranks(static_cast<double>(nc)));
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

void TransportSolver::sweep(const AngularBasis& basis, const std::vector<double>& source,
                            std::vector<double>& moments, Drive drive, SolveResult& result,
                            Linearity linearity) {
  const auto t0 = Clock::now();
  const mesh::StructuredGrid& grid = problem_.grid;
  const auto& quad = problem_.quadrature;
  const std::size_t nc = grid.cell_count(), nb = problem_.bins.count(), nd = quad.size();
  const int dim = grid.dimension();
  const std::size_t K = static_cast<std::size_t>(basis.moment_terms),
                    S = static_cast<std::size_t>(basis.source_terms);
  const bool output = &basis == &output_basis_;
  const sweep::Block block{grid.cells(0),   grid.cells(1),   grid.cells(2),
                           grid.spacing(0), grid.spacing(1), grid.spacing(2)};
  const bool store_flux = problem_.time && problem_.time->angular_flux && output;
  const Refraction* refraction = problem_.refraction;
  const bool coupled = !angular_state_.empty();
  const bool full = drive == Drive::full;
  // Bins coupled through psi (the frequency shift) are swept one after another in the
  // direction photons move, each taking its upwind neighbour's psi of this sweep
  // (Gauss-Seidel); otherwise all bins at once, the coupling from the last sweep. A bin
  // too small to share between threads costs more in turn than its saved sweeps.
  const bool bins_in_turn = terms_.needs().couples_bins && nd * nc >= kParallelUnknowns;
  const int bin_direction = terms_.bin_direction();
  // A bin's inflow: the external one plus the coupling terms' from the current psi;
  // refraction gathers its inflow from other batches batch by batch.
  auto prepare_inflow = [&](std::size_t g_begin, std::size_t g_end) {
    const auto first = static_cast<std::ptrdiff_t>(g_begin * nd * nc),
               last = static_cast<std::ptrdiff_t>(g_end * nd * nc);
    if (full && !external_inflow_.empty())
      std::copy(external_inflow_.begin() + first, external_inflow_.begin() + last,
                angular_inflow_.begin() + first);
    else
      std::fill(angular_inflow_.begin() + first, angular_inflow_.begin() + last, 0.0);
    for (std::size_t g = g_begin; g < g_end && terms_.needs().couples_bins; ++g)
      terms_.add_coupled_inflow(shape_, angular_state_, g, angular_inflow_);
  };
  inflow_is_zero_ = !(full && !external_inflow_.empty()) && !terms_.needs().couples_bins;
  // A refracting sweep reads angular_inflow_ only where it is not zero (sweep_refractive).
  if (coupled && !bins_in_turn && !(refraction && inflow_is_zero_)) prepare_inflow(0, nb);
  if (!face_ratios_.empty()) update_face_ratios();
  // The per-ordinate rows a lane reads: its own source (the couplings' inflow, or the
  // emission and time history) and its sigma_t where absorption depends on direction.
  const double* own_source = coupled                             ? angular_inflow_.data()
                             : full && !external_inflow_.empty() ? external_inflow_.data()
                                                                 : nullptr;
  double* flux_out = coupled            ? angular_state_.data()
                     : diagnostic_flux_ ? diagnostic_flux_
                     : store_flux       ? problem_.time->angular_flux->data()
                                        : nullptr;
  // sigma_t per ordinate implies a stored psi, hence coupled and an own source row.
  const bool directional = own_source != nullptr;

  // Each thread clears its own share of the moments (tens of MB in an output sweep): in
  // parallel, and on the core that then accumulates into it.
  const std::size_t moment_values = nb * nc * K;
  const bool parallel_sums = moment_values >= kParallelUnknowns && thread_buffers_.size() > 1;
#pragma omp parallel num_threads(threads_) if (parallel_sums)
  {
    const auto t = static_cast<std::size_t>(omp_get_thread_num());
    const std::size_t n = static_cast<std::size_t>(omp_get_num_threads());
    for (std::size_t i = t; i < thread_buffers_.size(); i += n) {
      ThreadBuffers& tb = thread_buffers_[i];
      std::fill_n(tb.moments.begin(), moment_values, 0.0);
      for (auto& c : tb.currents) std::fill(c.begin(), c.end(), 0.0);
      tb.fixups = 0;
    }
  }
  const auto& batches = layout_->batches();
  // One (bin, batch) item in phases, on faces [axis][face cell][lane]: the domain's
  // inflow (enter), then slab by slab of cells along the last axis the faces across ranks
  // copied in, the sweep, the faces across ranks copied out (cross, sweep_slab), then the
  // domain's outflow (leave). A serial run has one slab and runs the phases back to back.
  using Faces = std::array<double*, 3>;
  const auto enter = [&](std::size_t g, const SweepBatch& batch, const Faces& faces,
                         ThreadBuffers& tb) {
    const int L = batch.lanes(), real = batch.real_lanes();
    for (int a = 0; a < dim; ++a) {
      const int f = 2 * a + (batch.positive[a] ? 0 : 1);
      const std::size_t n = BoundaryConditions::face_cells(grid, a);
      const std::span<double> values(tb.face_values.data(), n);
      for (int l = real; l < L; ++l)  // padding lanes enter empty and stay so
        for (std::size_t i = 0; i < n; ++i) faces[a][SweepLayout::face_index(i, l, L)] = 0.0;
      if (problem_.ranks && problem_.ranks->interface(f)) continue;  // inside the domain: cross()
      for (int l = 0; l < real; ++l) {
        const std::size_t d = batch.ordinates[l];
        problem_.boundaries.inflow(f, g, d, values, drive == Drive::homogeneous);
        double sum = 0.0;
        for (std::size_t i = 0; i < n; ++i) {
          faces[a][SweepLayout::face_index(i, l, L)] = values[i];
          sum += values[i];
        }
        tb.currents[0][f * nb + g] +=
            quad[d].weight * std::abs(quad[d].omega[a]) * grid.face_area(a) * sum;
      }
    }
  };
  const auto cross = [&](std::size_t g, const SweepBatch& batch, const Faces& faces,
                         const Slab& slab, bool in) {
    const int L = batch.lanes(), real = batch.real_lanes();
    for (int a = 0; a < dim; ++a) {
      const int f = 2 * a + (batch.positive[a] == in ? 0 : 1);
      if (!problem_.ranks->interface(f)) continue;
      const auto [first, count] = face_portion(a, slab, in, batch.positive[dim - 1]);
      const std::size_t n = BoundaryConditions::face_cells(grid, a);
      std::vector<double>& across = in ? interface_inflow_[static_cast<std::size_t>(f)]
                                       : interface_outflow_[static_cast<std::size_t>(f)];
      for (int l = 0; l < real; ++l) {
        double* row = across.data() + (g * nd + batch.ordinates[l]) * n;
        for (std::size_t i = first; i < first + count; ++i)
          if (in)
            faces[a][SweepLayout::face_index(i, l, L)] = row[i];
          else
            row[i] = faces[a][SweepLayout::face_index(i, l, L)];
      }
    }
  };
  const auto sweep_slab = [&](std::size_t g, std::size_t b, const Faces& faces, ThreadBuffers& tb,
                              const Slab& slab) {
    if (refraction) {  // one slab, on the thread's faces
      sweep_refractive(b, g, output, source, tb, linearity);
      return;
    }
    const SweepBatch& batch = batches[b];
    const int L = batch.lanes(), real = batch.real_lanes();
    // The slab's cells and faces: offsets into the block's arrays (x fastest, so a slab
    // of the last axis is contiguous), the last axis's face carried slab to slab.
    const std::size_t last = static_cast<std::size_t>(dim - 1), layer = nc / grid.cells(dim - 1);
    const std::size_t c0 = slab.first * layer;
    sweep::Block part = block;
    (last == 0 ? part.nx : last == 1 ? part.ny : part.nz) = slab.count;
    sweep::BatchSweep job;
    job.lanes = L;
    job.real_lanes = real;
    for (int a = 0; a < 3; ++a) {
      job.positive[a] = batch.positive[a];
      job.coefficient[a] = batch.coefficient[a].data();
    }
    job.sigma_t = sigma_t_.data() + g * nc + c0;
    job.source = source.data() + (g * nc + c0) * S;
    job.source_basis = batch_bases_[b].source.data();
    job.source_terms = static_cast<int>(S);
    job.moments = tb.moments.data() + (g * nc + c0) * K;
    job.moment_basis =
        output ? batch_bases_[b].output_moments.data() : batch_bases_[b].iterate_moments.data();
    job.moment_terms = static_cast<int>(K);
    job.moment_basis_by_term = batch_bases_[b].moments_by_term(output);
    double* face_of[3];
    for (int a = 0; a < 3; ++a)
      face_of[a] =
          a < dim && static_cast<std::size_t>(a) != last
              ? faces[a] + slab.first *
                               (BoundaryConditions::face_cells(grid, a) / grid.cells(dim - 1)) *
                               static_cast<std::size_t>(L)
              : faces[a];
    job.x_face = face_of[0];
    job.y_face = face_of[1];
    job.z_face = face_of[2];
    job.scratch = tb.scratch.data();
    if (directional) {
      for (int l = 0; l < L; ++l) {  // padding reads lane 0's rows
        const std::size_t row = phase_index(g, batch.ordinates[l < real ? l : 0], 0, nd, nc);
        if (sigma_t_stride_) tb.sigma_rows[l] = sigma_t_.data() + row + c0;
        tb.source_rows[l] = own_source + row + c0;
      }
      // sigma_t per ordinate only where a removal depends on direction (the time term's
      // does not): otherwise the kernel reads the shared job.sigma_t.
      if (sigma_t_stride_) job.sigma_t_of = tb.sigma_rows.data();
      job.angular_source = tb.source_rows.data();
    }
    if (flux_out) {
      for (int l = 0; l < L; ++l)  // padding writes to a row of its own
        tb.flux_rows[l] = (l < real ? flux_out + phase_index(g, batch.ordinates[l], 0, nd, nc)
                                    : tb.padding_row.data()) +
                          c0;
      job.angular_flux = tb.flux_rows.data();
    }
    // The kernel's row buffers, where it reads or writes per-lane rows (sized on first use:
    // most sweeps have none).
    const std::size_t row_values =
        static_cast<std::size_t>(L + sweep::kRowBufferPad) * grid.cells(0);
    if ((directional || flux_out) && tb.row_rows.size() < 3 * row_values)
      tb.row_rows.resize(3 * row_values);
    job.row_source = tb.row_rows.data();
    job.row_sigma = job.row_source + row_values;
    job.row_flux = job.row_sigma + row_values;
    tb.fixups +=
        sweep::sweep_batch(part, job, dim, options_.scheme,
                           linearity == Linearity::linear ? sweep::Fixup::off : sweep::Fixup::on)
            .negative_fixups;
  };
  const auto leave = [&](std::size_t g, const SweepBatch& batch, const Faces& faces,
                         ThreadBuffers& tb) {
    const int L = batch.lanes(), real = batch.real_lanes();
    for (int a = 0; a < dim; ++a) {
      const int f = 2 * a + (batch.positive[a] ? 1 : 0);
      if (problem_.ranks && problem_.ranks->interface(f)) continue;  // cross() took it
      const std::size_t n = BoundaryConditions::face_cells(grid, a);
      const std::span<double> values(tb.face_values.data(), n);
      for (int l = 0; l < real; ++l) {
        const std::size_t d = batch.ordinates[l];
        double sum = 0.0;
        for (std::size_t i = 0; i < n; ++i) {
          values[i] = faces[a][SweepLayout::face_index(i, l, L)];
          sum += values[i];
        }
        tb.currents[1][f * nb + g] +=
            quad[d].weight * std::abs(quad[d].omega[a]) * grid.face_area(a) * sum;
        problem_.boundaries.record_outflow(f, g, d, values);
        if (problem_.ranks && problem_.ranks->wrapped(f))
          std::copy(values.begin(), values.end(),
                    wrap_outflow_[static_cast<std::size_t>(f)].data() + (g * nd + d) * n);
      }
    }
  };
  const auto thread_faces = [](ThreadBuffers& tb) {
    return Faces{tb.faces[0].data(), tb.faces[1].data(), tb.faces[2].data()};
  };
  const Slab whole{0, grid.cells(dim - 1)};
  for (std::size_t turn = 0; turn < (bins_in_turn ? nb : 1); ++turn) {
    const std::size_t g_begin = !bins_in_turn ? 0 : bin_direction < 0 ? nb - 1 - turn : turn;
    const std::size_t g_end = bins_in_turn ? g_begin + 1 : nb;
    if (bins_in_turn) prepare_inflow(g_begin, g_end);
    for (const auto& groups : stage_groups_)
      for (const std::vector<std::size_t>& stage : groups) {
        // A block of a distributed run: this direction group's inflow across interfaces
        // comes from the upwind ranks' sweep of it, and its outflow goes downwind,
        // task by task and slab by slab (the KBA pipeline). Each direction group is swept
        // once per turn, whichever stage holds it on this rank (a block without the
        // domain's reflective faces has fewer stages). Tags repeat every 4,000 turns (bins
        // swept one by one), staying below the wrapped faces' and the index's tags (32,500
        // on) and MPI's guaranteed 32,767: messages between two ranks with one tag match
        // in the order they were sent, as the tasks and slabs of one group rely on.
        const int tag = static_cast<int>((turn % 4000) * 8) + octant_code(batches[stage[0]]);
        const Pipeline pipeline = pipeline_of(stage, g_end - g_begin);
        const std::size_t items = pipeline.items, per_task = pipeline.per_task,
                          slabs = pipeline.slabs;
        if (problem_.ranks) post_interface_receives(stage, g_begin, pipeline, tag);
        // Waking threads costs microseconds: a stage of a few thousand unknowns runs alone.
        std::size_t lanes = 0;
        for (std::size_t b : stage) lanes += static_cast<std::size_t>(batches[b].real_lanes());
        const bool worth_threads = lanes * (g_end - g_begin) * nc >= kParallelUnknowns;
        const auto item_of = [&](std::size_t item) {
          return std::pair{g_begin + item / stage.size(), stage[item % stage.size()]};
        };
        for (std::size_t task = 0; task * per_task < items; ++task) {
          const std::size_t t_begin = task * per_task, t_end = std::min(items, t_begin + per_task);
          // Static schedules: every (bin, batch) costs about the same, and a fixed
          // assignment makes the per-thread sums, hence the results, reproducible.
          if (slabs == 1) {
            if (problem_.ranks) receive_task(stage, g_begin, pipeline, task, 0);
#pragma omp parallel num_threads(threads_) if (worth_threads)
            {
              ThreadBuffers& tb = thread_buffers_[static_cast<std::size_t>(omp_get_thread_num())];
              const Faces faces = thread_faces(tb);
#pragma omp for schedule(static)
              for (std::size_t item = t_begin; item < t_end; ++item) {
                const auto [g, b] = item_of(item);
                enter(g, batches[b], faces, tb);
                if (problem_.ranks) cross(g, batches[b], faces, whole, true);
                sweep_slab(g, b, faces, tb, whole);
                if (problem_.ranks) cross(g, batches[b], faces, whole, false);
                leave(g, batches[b], faces, tb);
              }
            }
            if (problem_.ranks) send_task(stage, g_begin, pipeline, task, 0, tag);
            continue;
          }
          // Slabs: each item keeps its own faces from slab to slab (a thread may sweep
          // several items of the task).
          if (item_faces_.size() < t_end - t_begin) item_faces_.resize(t_end - t_begin);
          for (auto& f : item_faces_)  // sized once: a no-op after the first sweep
            for (int a = 0; a < 3; ++a) f[a].resize(thread_buffers_[0].faces[a].size());
          const auto faces_of = [&](std::size_t item) {
            auto& f = item_faces_[item - t_begin];
            return Faces{f[0].data(), f[1].data(), f[2].data()};
          };
#pragma omp parallel num_threads(threads_) if (worth_threads)
          {
            ThreadBuffers& tb = thread_buffers_[static_cast<std::size_t>(omp_get_thread_num())];
#pragma omp for schedule(static)
            for (std::size_t item = t_begin; item < t_end; ++item) {
              const auto [g, b] = item_of(item);
              enter(g, batches[b], faces_of(item), tb);
            }
          }
          for (std::size_t s = 0; s < slabs; ++s) {
            receive_task(stage, g_begin, pipeline, task, s);
            const Slab slab = slab_of(s, slabs, pipeline.ascending);
#pragma omp parallel num_threads(threads_) if (worth_threads)
            {
              ThreadBuffers& tb = thread_buffers_[static_cast<std::size_t>(omp_get_thread_num())];
#pragma omp for schedule(static)
              for (std::size_t item = t_begin; item < t_end; ++item) {
                const auto [g, b] = item_of(item);
                const Faces faces = faces_of(item);
                cross(g, batches[b], faces, slab, true);
                sweep_slab(g, b, faces, tb, slab);
                cross(g, batches[b], faces, slab, false);
              }
            }
            send_task(stage, g_begin, pipeline, task, s, tag);
          }
#pragma omp parallel num_threads(threads_) if (worth_threads)
          {
            ThreadBuffers& tb = thread_buffers_[static_cast<std::size_t>(omp_get_thread_num())];
#pragma omp for schedule(static)
            for (std::size_t item = t_begin; item < t_end; ++item) {
              const auto [g, b] = item_of(item);
              leave(g, batches[b], faces_of(item), tb);
            }
          }
        }
      }
  }
  if (problem_.ranks) {
    linear::wait_for_sends();
    exchange_wrapped_faces();
  }

  // The threads' shares summed in thread order, 0 + t0 + t1 + ..., as a serial loop would.
  moments.resize(moment_values);
  const auto values = static_cast<std::ptrdiff_t>(moment_values);
#pragma omp parallel for schedule(static) num_threads(threads_) if (parallel_sums)
  for (std::ptrdiff_t i = 0; i < values; ++i) {
    double sum = 0.0;
    for (const auto& t : thread_buffers_) sum += t.moments[static_cast<std::size_t>(i)];
    moments[static_cast<std::size_t>(i)] = sum;
  }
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
  // Direction-dependent scattering: the in-scatter needs psi itself.
  if (K == S && S == 1 && terms_.scattering())
    terms_.scattering()->correct_moments(angular_state_, moments);
  result.sweeps += 1;
  result.sweep_seconds += seconds_since(t0);
}

int TransportSolver::octant_code(const SweepBatch& batch) {
  return (batch.positive[0] ? 1 : 0) | (batch.positive[1] ? 2 : 0) | (batch.positive[2] ? 4 : 0);
}

std::vector<std::vector<std::size_t>> TransportSolver::interface_groups(
    const std::vector<std::size_t>& stage) const {
  if (!problem_.ranks) return {stage};
  // One group per sweep direction, in the order this rank's upwind ranks finish them:
  // by the number of ranks upwind of it (then by direction, the same on every rank). A
  // rank waits only on groups of fewer ranks upwind, so no cycle of waits can form.
  const RankFaces& r = *problem_.ranks;
  const auto& batches = layout_->batches();
  const int dim = problem_.grid.dimension();
  std::vector<std::vector<std::size_t>> groups(8);
  for (std::size_t b : stage)
    groups[static_cast<std::size_t>(octant_code(batches[b]))].push_back(b);
  std::vector<std::pair<int, int>> order;  // (ranks upwind, direction)
  for (int o = 0; o < 8; ++o) {
    if (groups[static_cast<std::size_t>(o)].empty()) continue;
    int upwind = 0;
    for (int a = 0; a < dim; ++a) {
      const auto i = static_cast<std::size_t>(a);
      upwind += (o >> a) & 1 ? r.coordinate[i] : r.ranks[i] - 1 - r.coordinate[i];
    }
    order.emplace_back(upwind, o);
  }
  std::sort(order.begin(), order.end());
  std::vector<std::vector<std::size_t>> sorted;
  for (const auto& [upwind, o] : order)
    sorted.push_back(std::move(groups[static_cast<std::size_t>(o)]));
  return sorted;
}

std::size_t TransportSolver::pipeline_tasks(std::size_t group_unknowns) const {
  // KBA's trade: a sweep of T tasks per group takes about (8 T + F)(w / T + o), with w a
  // group's work, o what a task costs besides (its messages, copies and fork-join: 40-70
  // us measured on the CI machine) and F the pipeline fill in tasks: the ranks upwind of
  // the far corner less the one that the groups' order hides (1 x 2 and 2 x 2 grids
  // overlap fully, scripts/kba-model). Best at T = sqrt(F w / (8 o)). The same on every
  // rank: w from the largest block.
  const RankFaces& r = *problem_.ranks;
  int fill = -1;
  for (int a = 0; a < problem_.grid.dimension(); ++a)
    fill += r.ranks[static_cast<std::size_t>(a)] - 1;
  if (fill <= 0) return 1;
  const double work = static_cast<double>(group_unknowns) *
                      static_cast<double>(largest_block_cells_) * kGrindSeconds;
  const double best = std::sqrt(static_cast<double>(fill) * work / (8.0 * kTaskSeconds));
  return static_cast<std::size_t>(std::clamp(std::round(best), 1.0, 64.0));
}

TransportSolver::Pipeline TransportSolver::pipeline_of(const std::vector<std::size_t>& group,
                                                       std::size_t bins) const {
  const SweepBatch& first = layout_->batches()[group[0]];
  Pipeline p;
  p.items = group.size() * bins;
  p.ascending = first.positive[problem_.grid.dimension() - 1];
  std::size_t unknowns = 0;  // per cell
  for (std::size_t b : group) unknowns += bins * layout_->batches()[b].ordinates.size();
  p.per_task = items_per_task(p.items, unknowns);
  p.slabs = slab_count(p.items, unknowns);
  return p;
}

std::size_t TransportSolver::items_per_task(std::size_t items, std::size_t group_unknowns) const {
  if (!problem_.ranks) return items;
  const int asked = problem_.ranks->pipeline_items;
  if (asked >= 0) return asked == 0 ? items : static_cast<std::size_t>(asked);
  // At least one item per thread; the rest of the tasks are slabs (slab_count).
  const std::size_t tasks = pipeline_tasks(group_unknowns);
  return std::max(widest_threads_, (items + tasks - 1) / tasks);
}

std::size_t TransportSolver::slab_count(std::size_t items, std::size_t group_unknowns) const {
  const int dim = problem_.grid.dimension();
  if (!problem_.ranks || problem_.refraction || dim == 1)
    return 1;  // a refracting batch sweeps whole
  const std::size_t cells = problem_.grid.cells(dim - 1);
  const int asked = problem_.ranks->pipeline_slabs;
  if (asked > 0) return std::min(cells, static_cast<std::size_t>(asked));
  // The tasks the items do not make, in slabs at least kSlabCells thick.
  const std::size_t per_task = items_per_task(items, group_unknowns),
                    tasks = (items + per_task - 1) / per_task;
  const std::size_t wanted = (pipeline_tasks(group_unknowns) + tasks - 1) / tasks;
  return std::max<std::size_t>(1, std::min(cells / kSlabCells, wanted));
}

TransportSolver::Slab TransportSolver::slab_of(std::size_t s, std::size_t slabs,
                                               bool ascending) const {
  const std::size_t cells = problem_.grid.cells(problem_.grid.dimension() - 1),
                    k = ascending ? s : slabs - 1 - s;
  return {k * cells / slabs, (k + 1) * cells / slabs - k * cells / slabs};
}

std::pair<std::size_t, std::size_t> TransportSolver::face_portion(int axis, const Slab& slab,
                                                                  bool in, bool ascending) const {
  const mesh::StructuredGrid& grid = problem_.grid;
  const int last = grid.dimension() - 1;
  const std::size_t cells = grid.cells(last), n = BoundaryConditions::face_cells(grid, axis);
  if (axis != last)
    return {slab.first * (n / cells), slab.count * (n / cells)};  // the slab's layers
  // The last axis's face: whole, into the first slab swept and out of the last.
  const bool low = slab.first == 0, high = slab.first + slab.count == cells;
  return (in ? (ascending ? low : high) : (ascending ? high : low))
             ? std::pair<std::size_t, std::size_t>{0, n}
             : std::pair<std::size_t, std::size_t>{0, 0};
}

template <class F>
void TransportSolver::for_each_task_slot(const std::vector<std::size_t>& group, std::size_t g_begin,
                                         const Pipeline& p, std::size_t task, F&& f) const {
  // Items are (bin, batch) pairs, bin-major, as the sweep takes them; the same order on
  // both sides of a face.
  for (std::size_t item = task * p.per_task; item < std::min(p.items, (task + 1) * p.per_task);
       ++item)
    for (std::size_t d : layout_->batches()[group[item % group.size()]].ordinates)
      f(g_begin + item / group.size(), d);
}

void TransportSolver::post_interface_receives(const std::vector<std::size_t>& group,
                                              std::size_t g_begin, const Pipeline& p, int tag) {
  const RankFaces& r = *problem_.ranks;
  const mesh::StructuredGrid& grid = problem_.grid;
  const SweepBatch& first = layout_->batches()[group[0]];
  std::size_t posted = 0;
  for (std::size_t task = 0; task * p.per_task < p.items; ++task) {
    std::size_t slots = 0;
    for_each_task_slot(group, g_begin, p, task, [&](std::size_t, std::size_t) { ++slots; });
    for (std::size_t s = 0; s < p.slabs; ++s)
      for (int a = 0; a < grid.dimension(); ++a) {
        const int f = 2 * a + (first.positive[a] ? 0 : 1);
        const std::size_t count =
            face_portion(a, slab_of(s, p.slabs, p.ascending), true, p.ascending).second;
        if (!r.interface(f) || count == 0) continue;
        if (posted == inbox_.size()) inbox_.emplace_back();
        Inbox& in = inbox_[posted++];
        in.face = f;
        in.task = task;
        in.slab = s;
        in.values.resize(slots * count);
        in.handle = linear::post_receive(r.neighbour[static_cast<std::size_t>(f)], tag, in.values);
      }
  }
  inbox_.resize(posted);
}

void TransportSolver::receive_task(const std::vector<std::size_t>& group, std::size_t g_begin,
                                   const Pipeline& p, std::size_t task, std::size_t s) {
  const mesh::StructuredGrid& grid = problem_.grid;
  const std::size_t nd = problem_.quadrature.size();
  const Slab slab = slab_of(s, p.slabs, p.ascending);
  for (Inbox& in : inbox_) {
    if (in.task != task || in.slab != s) continue;
    linear::wait_for_receive(in.handle);
    const std::size_t n = BoundaryConditions::face_cells(grid, in.face / 2);
    const auto [begin, count] = face_portion(in.face / 2, slab, true, p.ascending);
    const double* m = in.values.data();
    std::vector<double>& face = interface_inflow_[static_cast<std::size_t>(in.face)];
    for_each_task_slot(group, g_begin, p, task, [&](std::size_t g, std::size_t d) {
      std::copy(m, m + count, face.data() + (g * nd + d) * n + begin);
      m += count;
    });
  }
}

void TransportSolver::send_task(const std::vector<std::size_t>& group, std::size_t g_begin,
                                const Pipeline& p, std::size_t task, std::size_t s, int tag) {
  const RankFaces& r = *problem_.ranks;
  const mesh::StructuredGrid& grid = problem_.grid;
  const std::size_t nd = problem_.quadrature.size();
  const SweepBatch& first = layout_->batches()[group[0]];
  const Slab slab = slab_of(s, p.slabs, p.ascending);
  for (int a = 0; a < grid.dimension(); ++a) {
    const int f = 2 * a + (first.positive[a] ? 1 : 0);
    const auto [begin, count] = face_portion(a, slab, false, p.ascending);
    if (!r.interface(f) || count == 0) continue;
    const std::size_t n = BoundaryConditions::face_cells(grid, a);
    const std::vector<double>& face = interface_outflow_[static_cast<std::size_t>(f)];
    std::vector<double> message;
    message.reserve(count * (p.per_task * first.ordinates.size()));
    for_each_task_slot(group, g_begin, p, task, [&](std::size_t g, std::size_t d) {
      const double* slot = face.data() + (g * nd + d) * n + begin;
      message.insert(message.end(), slot, slot + count);
    });
    linear::send_to(r.neighbour[static_cast<std::size_t>(f)], tag, message);
  }
}

void TransportSolver::exchange_wrapped_faces() {
  // Lagged a pass, as the whole grid's periodic inflow is: the rank at the axis's other
  // end stores this pass's outflow through its face as the next pass's inflow through the
  // opposite one. Only the ordinates leaving through the face travel.
  const RankFaces& r = *problem_.ranks;
  const mesh::StructuredGrid& grid = problem_.grid;
  const auto& quad = problem_.quadrature;
  const std::size_t nb = problem_.bins.count(), nd = quad.size();
  constexpr int kWrapTag = 32500;
  std::array<std::vector<double>, 6> inbox;
  std::array<std::size_t, 6> handle{};
  for (int f = 0; f < 2 * grid.dimension(); ++f) {
    if (!r.wrapped(f)) continue;
    std::size_t entering = 0;
    for (std::size_t d = 0; d < nd; ++d) entering += inflow_face(f / 2, quad[d].omega) == f;
    auto& in = inbox[static_cast<std::size_t>(f)];
    in.resize(nb * entering * BoundaryConditions::face_cells(grid, f / 2));
    handle[static_cast<std::size_t>(f)] =
        linear::post_receive(r.wrap[static_cast<std::size_t>(f)], kWrapTag + (f ^ 1), in);
  }
  for (int f = 0; f < 2 * grid.dimension(); ++f) {
    if (!r.wrapped(f)) continue;
    const std::size_t n = BoundaryConditions::face_cells(grid, f / 2);
    std::vector<double> message;
    for (std::size_t g = 0; g < nb; ++g)
      for (std::size_t d = 0; d < nd; ++d)
        if (outflow_face(f / 2, quad[d].omega) == f) {
          const double* slot = wrap_outflow_[static_cast<std::size_t>(f)].data() + (g * nd + d) * n;
          message.insert(message.end(), slot, slot + n);
        }
    linear::send_to(r.wrap[static_cast<std::size_t>(f)], kWrapTag + f, message);
  }
  for (int f = 0; f < 2 * grid.dimension(); ++f) {
    if (!r.wrapped(f)) continue;
    linear::wait_for_receive(handle[static_cast<std::size_t>(f)]);
    const std::size_t n = BoundaryConditions::face_cells(grid, f / 2);
    const double* m = inbox[static_cast<std::size_t>(f)].data();
    for (std::size_t g = 0; g < nb; ++g)
      for (std::size_t d = 0; d < nd; ++d)
        if (inflow_face(f / 2, quad[d].omega) == f) {
          problem_.boundaries.record_outflow(f ^ 1, g, d, std::span<const double>(m, n));
          m += n;
        }
  }
  linear::wait_for_sends();
}

void TransportSolver::sweep_refractive(std::size_t b, std::size_t g, bool output,
                                       const std::vector<double>& source, ThreadBuffers& tb,
                                       Linearity linearity) {
  const mesh::StructuredGrid& grid = problem_.grid;
  const std::size_t nc = grid.cell_count(), nd = problem_.quadrature.size();
  const SweepBatch& batch = layout_->batches()[b];
  const Refraction::BatchCoupling& coupling = couplings_[b];
  const int L = batch.lanes(), real = batch.real_lanes();
  const int S = iterate_basis_.source_terms,
            K = output ? output_basis_.moment_terms : iterate_basis_.moment_terms;
  // Inflow from other batches, read from the freshest psi: batches of an earlier colour
  // (or stage) were swept in this sweep already, the others in the previous one.
  // Lane-innermost ([cell][lane]), as the kernel reads it: the ordinates' own inflow
  // (none unless a source, the time history or another bin gives one), then the
  // neighbouring batches'.
  const auto lanes = static_cast<std::size_t>(real);
  if (inflow_is_zero_) {
    std::fill_n(tb.inflow.begin(), lanes * nc, 0.0);
  } else {
    // Eight cells (a cache line of each lane's row) at a time: lane by lane over all
    // cells, each write would touch a line of its own.
    constexpr std::size_t kBlock = 8;
    for (std::size_t c0 = 0; c0 < nc; c0 += kBlock)
      for (std::size_t l = 0; l < lanes; ++l) {
        const double* own = angular_inflow_.data() + phase_index(g, batch.ordinates[l], 0, nd, nc);
        for (std::size_t c = c0; c < std::min(nc, c0 + kBlock); ++c)
          tb.inflow[c * lanes + l] = own[c];
      }
  }
  const std::size_t item = g * layout_->batches().size() + b;
  const bool second_order = !face_ratios_.empty();
  problem_.refraction->batch_inflow(g, angular_state_.data() + g * nd * nc, crossings_[b], lanes,
                                    tb.inflow.data(),
                                    second_order ? crossing_ratio_[item].data() : nullptr,
                                    second_order ? crossing_ratio_stride_[b].data() : nullptr);
  for (int l = 0; l < real; ++l) {
    const std::size_t row = phase_index(g, batch.ordinates[l], 0, nd, nc);
    tb.sigma_rows[l] = sigma_t_.data() + (sigma_t_stride_ ? row : g * nc);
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
  job.inflow = tb.inflow.data();
  for (int a = 0; a < 3; ++a)
    job.outflow_k[a] = coupling.outflow_k[static_cast<std::size_t>(a)].data();
  job.psi = tb.flux_rows.data();
  job.row_psi = tb.row_psi.data();
  job.moments = tb.moments.data() + g * nc * static_cast<std::size_t>(K);
  job.moment_basis =
      output ? batch_bases_[b].output_moments.data() : batch_bases_[b].iterate_moments.data();
  job.moment_terms = K;
  job.moment_basis_by_term = batch_bases_[b].moments_by_term(output);
  job.x_face = tb.faces[0].data();
  job.y_face = tb.faces[1].data();
  job.z_face = tb.faces[2].data();
  problem_.refraction->describe(g, job);
  job.coupling = coupling.view();
  if (tb.rate.size() < coupling.from.size()) tb.rate.resize(coupling.from.size());
  job.rate = tb.rate.data();
  job.order = upwind_orders_[item].data();
  if (second_order) {
    job.face_ratio = face_ratios_[item].data();
    job.ratio_stride =
        static_cast<std::ptrdiff_t>(sweep::ratio_block(static_cast<std::size_t>(real)));
  }
  job.repaired = tb.repaired.data();
  job.numerator = tb.scratch.data();
  job.denominator = job.numerator + L;
  job.source_of = job.denominator + L;
  job.cell_psi = job.source_of + L;
  job.removal_of = job.cell_psi + L;
  tb.fixups += sweep::sweep_batch_refractive(
                   {grid.cells(0), grid.cells(1), grid.cells(2), grid.spacing(0), grid.spacing(1),
                    grid.spacing(2)},
                   job, grid.dimension(), options_.scheme,
                   linearity == Linearity::linear ? sweep::Fixup::off : sweep::Fixup::on)
                   .negative_fixups;
}

void TransportSolver::build_face_ratios() {
  const Refraction& r = *problem_.refraction;
  const auto& batches = layout_->batches();
  const std::size_t nc = problem_.grid.cell_count(), nb = problem_.bins.count(), B = batches.size();
  std::vector<std::size_t> lane_of(problem_.quadrature.size(), 0);
  std::vector<std::size_t> lanes(B);  // the real lanes, as the coupling's slots count them
  for (std::size_t b = 0; b < B; ++b) {
    lanes[b] = couplings_[b].direction.size() / 3;
    for (std::size_t l = 0; l < batches[b].ordinates.size(); ++l)
      lane_of[batches[b].ordinates[l]] = l;
  }
  // mu = 1 until a sweep has a psi to take it from (and in slots no face flows out of).
  face_ratios_.resize(nb * B);
  for (std::size_t g = 0; g < nb; ++g)
    for (std::size_t b = 0; b < B; ++b)
      face_ratios_[g * B + b].assign(nc * sweep::ratio_block(lanes[b]), 1.0);
  const auto slot = [&](std::size_t g, std::size_t d, std::size_t face) {
    const std::size_t b = static_cast<std::size_t>(batch_of_[d]);
    return face_ratios_[g * B + b].data() + r.slot_of(d, face) * lanes[b] + lane_of[d];
  };
  const auto stride = [&](std::size_t d) {
    return sweep::ratio_block(lanes[static_cast<std::size_t>(batch_of_[d])]);
  };
  ratio_targets_.resize(nb);
  for (std::size_t g = 0; g < nb; ++g) {
    AngularReconstruction::RatioTargets& t = ratio_targets_[g];
    for (std::size_t f = 0; f < r.face_count(); ++f) {
      t.forward.push_back(slot(g, r.face_from(f), f));
      t.forward_stride.push_back(stride(r.face_from(f)));
      t.backward.push_back(slot(g, r.face_to(f), f));
      t.backward_stride.push_back(stride(r.face_to(f)));
    }
  }
  crossing_ratio_.resize(nb * B);
  crossing_ratio_stride_.resize(B);
  for (std::size_t b = 0; b < B; ++b) {
    const Refraction::BatchCrossing& x = crossings_[b];
    for (std::size_t e = 0; e < x.face.size(); ++e) {
      crossing_ratio_stride_[b].push_back(stride(x.from[e]));
      for (std::size_t g = 0; g < nb; ++g)
        crossing_ratio_[g * B + b].push_back(slot(g, x.from[e], x.face[e]));
    }
  }
}

void TransportSolver::update_face_ratios() {
  const AngularReconstruction& r = *problem_.refraction->reconstruction();
  const std::size_t nc = problem_.grid.cell_count(), nd = problem_.quadrature.size(),
                    nb = problem_.bins.count();
  for (std::size_t g = 0; g < nb; ++g)
    r.ratios(angular_state_.data() + g * nd * nc, problem_.refraction->gradient(g), nc,
             ratio_targets_[g], threads_);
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
  return result;
}

void TransportSolver::project_non_negative(std::vector<double>& moments) const {
  if (!flux_non_negative_) return;
  const std::size_t S = static_cast<std::size_t>(source_terms_);
  for (std::size_t gc = 0; gc < moments.size() / S; ++gc)
    moments[gc * S] = std::max(moments[gc * S], 0.0);
}

}  // namespace ordinate
