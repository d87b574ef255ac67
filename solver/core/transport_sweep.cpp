#include <omp.h>

#include <algorithm>
#include <cmath>
#include <span>

#include "solver/core/block_exchange.hpp"
#include "solver/core/transport_solver.hpp"
#include "solver/linear/ranks.hpp"
#include "solver/sweep/sweep_kernel.hpp"

// The sweep operator: one application of L^-1 to a source, over the plan's stages and
// direction groups (solver/core/sweep_plan.hpp), each (bin, batch) item on a thread of its
// own with its own faces and moment sums; the kernels in solver/sweep do the cells.

namespace ordinate {

void TransportSolver::sweep(const AngularBasis& basis, const std::vector<double>& source,
                            std::vector<double>& moments, Drive drive, SolveResult& result,
                            Linearity linearity) {
  const auto t0 = Clock::now();
  const std::size_t nc = problem_.grid.cell_count(), nb = problem_.bins.count();
  const Pass pass = begin_pass(basis, source, drive, linearity);
  problem_.boundaries.begin_pass();
  // Bins coupled through psi (the frequency shift) are swept one after another in the
  // direction photons move, each taking its upwind neighbour's psi of this sweep
  // (Gauss-Seidel); otherwise all bins at once, the coupling from the last sweep. A bin
  // too small to share between threads costs more in turn than its saved sweeps.
  const bool bins_in_turn =
      terms_.needs().couples_bins && problem_.quadrature.size() * nc >= kParallelUnknowns;
  const int bin_direction = terms_.bin_direction();
  inflow_is_zero_ = !(pass.full && !external_inflow_.empty()) && !terms_.needs().couples_bins;
  // A refracting sweep reads angular_inflow_ only where it is not zero (sweep_refractive).
  const bool coupled = !angular_state_.empty();
  if (coupled && !bins_in_turn && !(problem_.refraction && inflow_is_zero_))
    prepare_inflow(pass, 0, nb);
  if (!face_ratios_.empty()) update_face_ratios();
  clear_thread_sums(pass);
  for (std::size_t turn = 0; turn < (bins_in_turn ? nb : 1); ++turn) {
    const std::size_t g_begin = !bins_in_turn ? 0 : bin_direction < 0 ? nb - 1 - turn : turn;
    const std::size_t g_end = bins_in_turn ? g_begin + 1 : nb;
    if (bins_in_turn) prepare_inflow(pass, g_begin, g_end);
    for (const auto& groups : plan_->stage_groups())
      for (const std::vector<std::size_t>& group : groups)
        sweep_group(pass, group, g_begin, g_end, turn);
  }
  if (exchange_) {
    linear::wait_for_sends();
    exchange_->exchange_wrapped_faces(problem_.boundaries);
  }
  gather_thread_sums(pass, moments, result);
  // Direction-dependent scattering: the in-scatter needs psi itself.
  if (pass.K == pass.S && pass.S == 1 && terms_.scattering())
    terms_.scattering()->correct_moments(angular_state_, moments);
  result.sweeps += 1;
  result.sweep_seconds += std::chrono::duration<double>(Clock::now() - t0).count();
}

TransportSolver::Pass TransportSolver::begin_pass(const AngularBasis& basis,
                                                  const std::vector<double>& source, Drive drive,
                                                  Linearity linearity) {
  Pass pass;
  pass.source = &source;
  pass.drive = drive;
  pass.linearity = linearity;
  pass.output = &basis == &output_basis_;
  pass.full = drive == Drive::full;
  pass.K = static_cast<std::size_t>(basis.moment_terms);
  pass.S = static_cast<std::size_t>(basis.source_terms);
  // Each thread's share of the moments, cleared and summed in parallel where large.
  pass.moment_values = problem_.bins.count() * problem_.grid.cell_count() * pass.K;
  pass.parallel_sums = pass.moment_values >= kParallelUnknowns && thread_buffers_.size() > 1;
  const bool coupled = !angular_state_.empty();
  const bool store_flux = problem_.time && problem_.time->angular_flux && pass.output;
  // The per-ordinate rows a lane reads: its own source (the couplings' inflow, or the
  // emission and time history) and its sigma_t where absorption depends on direction.
  pass.own_source = coupled                                  ? angular_inflow_.data()
                    : pass.full && !external_inflow_.empty() ? external_inflow_.data()
                                                             : nullptr;
  pass.flux_out = coupled            ? angular_state_.data()
                  : diagnostic_flux_ ? diagnostic_flux_
                  : store_flux       ? problem_.time->angular_flux->data()
                                     : nullptr;
  return pass;
}

void TransportSolver::prepare_inflow(const Pass& pass, std::size_t g_begin, std::size_t g_end) {
  // A bin's inflow: the external one plus the coupling terms' from the current psi;
  // refraction gathers its inflow from other batches batch by batch.
  const std::size_t block = problem_.quadrature.size() * problem_.grid.cell_count();
  const auto first = static_cast<std::ptrdiff_t>(g_begin * block),
             last = static_cast<std::ptrdiff_t>(g_end * block);
  if (pass.full && !external_inflow_.empty())
    std::copy(external_inflow_.begin() + first, external_inflow_.begin() + last,
              angular_inflow_.begin() + first);
  else
    std::fill(angular_inflow_.begin() + first, angular_inflow_.begin() + last, 0.0);
  for (std::size_t g = g_begin; g < g_end && terms_.needs().couples_bins; ++g)
    terms_.add_coupled_inflow(shape_, angular_state_, g, angular_inflow_);
}

void TransportSolver::clear_thread_sums(const Pass& pass) {
  // Each thread clears its own share of the moments (tens of MB in an output sweep): in
  // parallel, and on the core that then accumulates into it.
  const std::size_t moment_values = pass.moment_values;
#pragma omp parallel num_threads(threads_) if (pass.parallel_sums)
  {
    const auto t = static_cast<std::size_t>(omp_get_thread_num());
    const std::size_t n = static_cast<std::size_t>(omp_get_num_threads());
    for (std::size_t i = t; i < thread_buffers_.size(); i += n) {
      ThreadBuffers& tb = thread_buffers_[i];
      std::fill_n(tb.moments.begin(), moment_values, 0.0);
      for (auto& c : tb.currents) std::fill(c.begin(), c.end(), 0.0);
      for (auto& side : tb.face_maps)
        for (auto& m : side) std::fill(m.begin(), m.end(), 0.0);
      tb.fixups = 0;
    }
  }
}

void TransportSolver::gather_thread_sums(const Pass& pass, std::vector<double>& moments,
                                         SolveResult& result) const {
  // The threads' shares summed in thread order, 0 + t0 + t1 + ..., as a serial loop would.
  const std::size_t nb = problem_.bins.count();
  const std::size_t moment_values = pass.moment_values;
  const bool parallel_sums = pass.parallel_sums;
  moments.resize(moment_values);
  const auto values = static_cast<std::ptrdiff_t>(moment_values);
#pragma omp parallel for schedule(static) num_threads(threads_) if (parallel_sums)
  for (std::ptrdiff_t i = 0; i < values; ++i) {
    double sum = 0.0;
    for (const auto& t : thread_buffers_) sum += t.moments[static_cast<std::size_t>(i)];
    moments[static_cast<std::size_t>(i)] = sum;
  }
  for (int f = 0; f < 6; ++f) {
    FaceCurrents& face = result.faces[f];
    face.inflow.assign(nb, 0.0);
    face.outflow.assign(nb, 0.0);
    for (const auto& t : thread_buffers_)
      for (std::size_t g = 0; g < nb; ++g) {
        face.inflow[g] += t.currents[0][f * nb + g];
        face.outflow[g] += t.currents[1][f * nb + g];
      }
    if (!pass.output || thread_buffers_.front().face_maps[0][f].empty()) continue;
    face.inflow_map.assign(thread_buffers_.front().face_maps[0][f].size(), 0.0);
    face.outflow_map.assign(face.inflow_map.size(), 0.0);
    for (const auto& t : thread_buffers_)
      for (std::size_t i = 0; i < face.inflow_map.size(); ++i) {
        face.inflow_map[i] += t.face_maps[0][f][i];
        face.outflow_map[i] += t.face_maps[1][f][i];
      }
  }
  result.negative_fixups = 0;
  for (const auto& t : thread_buffers_) result.negative_fixups += t.fixups;
}

void TransportSolver::sweep_group(const Pass& pass, const std::vector<std::size_t>& group,
                                  std::size_t g_begin, std::size_t g_end, std::size_t turn) {
  // A block of a distributed run: this direction group's inflow across interfaces comes
  // from the upwind ranks' sweep of it, and its outflow goes downwind, task by task and
  // slab by slab (the KBA pipeline). Each direction group is swept once per turn,
  // whichever stage holds it on this rank (a block without the domain's reflective faces
  // has fewer stages). Tags repeat every 4,000 turns (bins swept one by one), staying
  // below the wrapped faces' and the index's tags (32,500 on) and MPI's guaranteed
  // 32,767: messages between two ranks with one tag match in the order they were sent, as
  // the tasks and slabs of one group rely on.
  const auto& batches = plan_->batches();
  const int tag = static_cast<int>((turn % 4000) * 8) + SweepPlan::octant_code(batches[group[0]]);
  const SweepPlan::Pipeline pipeline = plan_->pipeline_of(group, g_end - g_begin);
  if (exchange_) exchange_->post_receives(group, g_begin, pipeline, tag);
  // Waking threads costs microseconds: a group of a few thousand unknowns runs alone.
  std::size_t lanes = 0;
  for (std::size_t b : group) lanes += static_cast<std::size_t>(batches[b].real_lanes());
  const bool worth_threads =
      lanes * (g_end - g_begin) * problem_.grid.cell_count() >= kParallelUnknowns;
  const Items items{group, g_begin, pipeline, 0, 0, 0, worth_threads};
  for (std::size_t task = 0; task * pipeline.per_task < pipeline.items; ++task) {
    Items part = items;
    part.task = task;
    part.begin = task * pipeline.per_task;
    part.end = std::min(pipeline.items, part.begin + pipeline.per_task);
    if (pipeline.slabs == 1)
      sweep_task_whole(pass, part, tag);
    else
      sweep_task_in_slabs(pass, part, tag);
  }
}

void TransportSolver::sweep_task_whole(const Pass& pass, const Items& items, int tag) {
  // Static schedules: every (bin, batch) costs about the same, and a fixed assignment
  // makes the per-thread sums, hence the results, reproducible.
  const auto& batches = plan_->batches();
  const SweepPlan::Slab whole = plan_->whole();
  if (exchange_) exchange_->receive_task(items.group, items.g_begin, items.pipeline, items.task, 0);
#pragma omp parallel num_threads(threads_) if (items.worth_threads)
  {
    ThreadBuffers& tb = thread_buffers_[static_cast<std::size_t>(omp_get_thread_num())];
    const Faces faces{tb.faces[0].data(), tb.faces[1].data(), tb.faces[2].data()};
#pragma omp for schedule(static)
    for (std::size_t item = items.begin; item < items.end; ++item) {
      const auto [g, b] = items.of(item);
      enter(pass, g, batches[b], faces, tb);
      if (exchange_) exchange_->cross(g, batches[b], faces, whole, true);
      sweep_slab(pass, g, b, faces, tb, whole);
      if (exchange_) exchange_->cross(g, batches[b], faces, whole, false);
      leave(pass, g, batches[b], faces, tb);
    }
  }
  if (exchange_)
    exchange_->send_task(items.group, items.g_begin, items.pipeline, items.task, 0, tag);
}

void TransportSolver::sweep_task_in_slabs(const Pass& pass, const Items& items, int tag) {
  // Each item keeps its own faces from slab to slab (a thread may sweep several items of
  // the task).
  const auto& batches = plan_->batches();
  const std::size_t count = items.end - items.begin;
  if (item_faces_.size() < count) item_faces_.resize(count);
  for (auto& f : item_faces_)  // sized once: a no-op after the first sweep
    for (int a = 0; a < 3; ++a) f[a].resize(thread_buffers_[0].faces[a].size());
  const auto faces_of = [&](std::size_t item) {
    auto& f = item_faces_[item - items.begin];
    return Faces{f[0].data(), f[1].data(), f[2].data()};
  };
#pragma omp parallel num_threads(threads_) if (items.worth_threads)
  {
    ThreadBuffers& tb = thread_buffers_[static_cast<std::size_t>(omp_get_thread_num())];
#pragma omp for schedule(static)
    for (std::size_t item = items.begin; item < items.end; ++item) {
      const auto [g, b] = items.of(item);
      enter(pass, g, batches[b], faces_of(item), tb);
    }
  }
  const SweepPlan::Pipeline& p = items.pipeline;
  for (std::size_t s = 0; s < p.slabs; ++s) {
    exchange_->receive_task(items.group, items.g_begin, p, items.task, s);
    const SweepPlan::Slab slab = plan_->slab_of(s, p.slabs, p.ascending);
#pragma omp parallel num_threads(threads_) if (items.worth_threads)
    {
      ThreadBuffers& tb = thread_buffers_[static_cast<std::size_t>(omp_get_thread_num())];
#pragma omp for schedule(static)
      for (std::size_t item = items.begin; item < items.end; ++item) {
        const auto [g, b] = items.of(item);
        const Faces faces = faces_of(item);
        exchange_->cross(g, batches[b], faces, slab, true);
        sweep_slab(pass, g, b, faces, tb, slab);
        exchange_->cross(g, batches[b], faces, slab, false);
      }
    }
    exchange_->send_task(items.group, items.g_begin, p, items.task, s, tag);
  }
#pragma omp parallel num_threads(threads_) if (items.worth_threads)
  {
    ThreadBuffers& tb = thread_buffers_[static_cast<std::size_t>(omp_get_thread_num())];
#pragma omp for schedule(static)
    for (std::size_t item = items.begin; item < items.end; ++item) {
      const auto [g, b] = items.of(item);
      leave(pass, g, batches[b], faces_of(item), tb);
    }
  }
}

void TransportSolver::enter(const Pass& pass, std::size_t g, const SweepBatch& batch,
                            const Faces& faces, ThreadBuffers& tb) {
  // The domain's inflow into a batch's faces [axis][face cell][lane], and its current.
  const mesh::StructuredGrid& grid = problem_.grid;
  const auto& quad = problem_.quadrature;
  const std::size_t nb = problem_.bins.count();
  const int L = batch.lanes(), real = batch.real_lanes();
  for (int a = 0; a < grid.dimension(); ++a) {
    const int f = 2 * a + (batch.positive[a] ? 0 : 1);
    const std::size_t n = BoundaryConditions::face_cells(grid, a);
    const std::span<double> values(tb.face_values.data(), n);
    for (int l = real; l < L; ++l)  // padding lanes enter empty and stay so
      for (std::size_t i = 0; i < n; ++i) faces[a][SweepLayout::face_index(i, l, L)] = 0.0;
    if (problem_.ranks && problem_.ranks->interface(f)) continue;  // inside the domain: cross()
    for (int l = 0; l < real; ++l) {
      const std::size_t d = batch.ordinates[l];
      problem_.boundaries.inflow(f, g, d, values, pass.drive == Drive::homogeneous);
      double sum = 0.0;
      for (std::size_t i = 0; i < n; ++i) {
        faces[a][SweepLayout::face_index(i, l, L)] = values[i];
        sum += values[i];
      }
      const double w_n = quad[d].weight * std::abs(quad[d].omega[a]);
      tb.currents[0][f * nb + g] += w_n * grid.face_area(a) * sum;
      if (pass.output && !tb.face_maps[0][f].empty())
        for (std::size_t i = 0; i < n; ++i) tb.face_maps[0][f][g * n + i] += w_n * values[i];
    }
  }
}

void TransportSolver::leave(const Pass& pass, std::size_t g, const SweepBatch& batch,
                            const Faces& faces, ThreadBuffers& tb) {
  // A batch's outflow through the domain's faces: its current, the boundary's record of
  // it (reflection), and a wrapped face's share for the rank across.
  const mesh::StructuredGrid& grid = problem_.grid;
  const auto& quad = problem_.quadrature;
  const std::size_t nb = problem_.bins.count();
  const int L = batch.lanes(), real = batch.real_lanes();
  for (int a = 0; a < grid.dimension(); ++a) {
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
      const double w_n = quad[d].weight * std::abs(quad[d].omega[a]);
      tb.currents[1][f * nb + g] += w_n * grid.face_area(a) * sum;
      if (pass.output && !tb.face_maps[1][f].empty())
        for (std::size_t i = 0; i < n; ++i) tb.face_maps[1][f][g * n + i] += w_n * values[i];
      problem_.boundaries.record_outflow(f, g, d, values);
      if (problem_.ranks && problem_.ranks->wrapped(f)) exchange_->keep_wrapped(f, g, d, values);
    }
  }
}

void TransportSolver::sweep_slab(const Pass& pass, std::size_t g, std::size_t b, const Faces& faces,
                                 ThreadBuffers& tb, const SweepPlan::Slab& slab) {
  if (problem_.refraction) {  // one slab, on the thread's faces
    sweep_refractive(b, g, pass.output, *pass.source, tb, pass.linearity);
    return;
  }
  const mesh::StructuredGrid& grid = problem_.grid;
  const std::size_t nc = grid.cell_count();
  const int dim = grid.dimension();
  const SweepBatch& batch = plan_->batches()[b];
  const int L = batch.lanes(), real = batch.real_lanes();
  // The slab's cells and faces: offsets into the block's arrays (x fastest, so a slab of
  // the last axis is contiguous), the last axis's face carried slab to slab.
  const std::size_t last = static_cast<std::size_t>(dim - 1), layer = nc / grid.cells(dim - 1);
  const std::size_t c0 = slab.first * layer;
  sweep::Block part{grid.cells(0),   grid.cells(1),   grid.cells(2),
                    grid.spacing(0), grid.spacing(1), grid.spacing(2)};
  (last == 0 ? part.nx : last == 1 ? part.ny : part.nz) = slab.count;
  sweep::BatchSweep job;
  job.lanes = L;
  job.real_lanes = real;
  for (int a = 0; a < 3; ++a) {
    job.positive[a] = batch.positive[a];
    job.coefficient[a] = batch.coefficient[a].data();
  }
  job.sigma_t = sigma_t_.data() + g * nc + c0;
  job.source = pass.source->data() + (g * nc + c0) * pass.S;
  job.source_basis = batch_bases_[b].source.data();
  job.source_terms = static_cast<int>(pass.S);
  job.moments = tb.moments.data() + (g * nc + c0) * pass.K;
  job.moment_basis =
      pass.output ? batch_bases_[b].output_moments.data() : batch_bases_[b].iterate_moments.data();
  job.moment_terms = static_cast<int>(pass.K);
  job.moment_basis_by_term = batch_bases_[b].moments_by_term(pass.output);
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
  // sigma_t per ordinate implies a stored psi, hence coupled and an own source row.
  const bool directional = pass.own_source != nullptr;
  if (directional) {
    for (int l = 0; l < L; ++l) {  // padding reads lane 0's rows
      const std::size_t row = shape_.row(g, batch.ordinates[l < real ? l : 0]);
      if (sigma_t_stride_) tb.sigma_rows[l] = sigma_t_.data() + row + c0;
      tb.source_rows[l] = pass.own_source + row + c0;
    }
    // sigma_t per ordinate only where a removal depends on direction (the time term's
    // does not): otherwise the kernel reads the shared job.sigma_t.
    if (sigma_t_stride_) job.sigma_t_of = tb.sigma_rows.data();
    job.angular_source = tb.source_rows.data();
  }
  if (pass.flux_out) {
    for (int l = 0; l < L; ++l)  // padding writes to a row of its own
      tb.flux_rows[l] =
          (l < real ? pass.flux_out + shape_.row(g, batch.ordinates[l]) : tb.padding_row.data()) +
          c0;
    job.angular_flux = tb.flux_rows.data();
  }
  // The kernel's row buffers, where it reads or writes per-lane rows (sized on first use:
  // most sweeps have none).
  const std::size_t row_values = static_cast<std::size_t>(L + sweep::kRowBufferPad) * grid.cells(0);
  if ((directional || pass.flux_out) && tb.row_rows.size() < 3 * row_values)
    tb.row_rows.resize(3 * row_values);
  job.row_source = tb.row_rows.data();
  job.row_sigma = job.row_source + row_values;
  job.row_flux = job.row_sigma + row_values;
  tb.fixups +=
      sweep::sweep_batch(part, job, dim, options_.scheme,
                         pass.linearity == Linearity::linear ? sweep::Fixup::off : sweep::Fixup::on)
          .negative_fixups;
}

void TransportSolver::sweep_refractive(std::size_t b, std::size_t g, bool output,
                                       const std::vector<double>& source, ThreadBuffers& tb,
                                       Linearity linearity) {
  const mesh::StructuredGrid& grid = problem_.grid;
  const std::size_t nc = grid.cell_count();
  const SweepBatch& batch = plan_->batches()[b];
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
        const double* own = angular_inflow_.data() + shape_.row(g, batch.ordinates[l]);
        for (std::size_t c = c0; c < std::min(nc, c0 + kBlock); ++c)
          tb.inflow[c * lanes + l] = own[c];
      }
  }
  const std::size_t item = g * plan_->batches().size() + b;
  const bool second_order = !face_ratios_.empty();
  problem_.refraction->batch_inflow(g, angular_state_.data() + shape_.bin_offset(g), crossings_[b],
                                    lanes, tb.inflow.data(),
                                    second_order ? crossing_ratio_[item].data() : nullptr,
                                    second_order ? crossing_ratio_stride_[b].data() : nullptr);
  for (int l = 0; l < real; ++l) {
    const std::size_t row = shape_.row(g, batch.ordinates[l]);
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
  const auto& batches = plan_->batches();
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
    const std::size_t b = static_cast<std::size_t>(plan_->batch_of()[d]);
    return face_ratios_[g * B + b].data() + r.slot_of(d, face) * lanes[b] + lane_of[d];
  };
  const auto stride = [&](std::size_t d) {
    return sweep::ratio_block(lanes[static_cast<std::size_t>(plan_->batch_of()[d])]);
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
  const std::size_t nc = problem_.grid.cell_count(), nb = problem_.bins.count();
  for (std::size_t g = 0; g < nb; ++g)
    r.ratios(angular_state_.data() + shape_.bin_offset(g), problem_.refraction->gradient(g), nc,
             ratio_targets_[g], threads_);
}

}  // namespace ordinate
