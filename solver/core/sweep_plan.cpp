#include "solver/core/sweep_plan.hpp"

#include <algorithm>
#include <cmath>

#include "solver/linear/ranks.hpp"
#include "solver/problem/boundary_conditions.hpp"
#include "solver/terms/refraction.hpp"

namespace ordinate {

SweepPlan::SweepPlan(const TransportProblem& problem, int threads, bool couples_bins)
    : grid_(problem.grid), ranks_(problem.ranks), refraction_(problem.refraction != nullptr) {
  const auto& quad = problem.quadrature;
  const auto& stages = ranks_ ? ranks_->sweep_stages : problem.boundaries.sweep_stages();
  // Batches: split each direction group so that every thread has a (bin, batch) item
  // even in the smallest stage.
  std::size_t smallest = quad.size();
  for (const auto& stage : stages) smallest = std::min(smallest, stage.size());
  const std::size_t per_stage =
      std::max<std::size_t>(1, smallest * (couples_bins ? 1 : problem.bins.count()));
  // A refracting batch solves the angular coupling between its lanes cell by cell, so
  // it is kept whole: splitting it would lag that coupling by a sweep.
  const int chunks =
      refraction_
          ? 1
          : static_cast<int>((static_cast<std::size_t>(threads) + per_stage - 1) / per_stage);
  layout_ = std::make_unique<SweepLayout>(
      grid_, quad, ranks_ ? ranks_->sweep_groups : problem.boundaries.sweep_groups(), stages,
      chunks);
  batch_of_.assign(quad.size(), -1);
  for (std::size_t b = 0; b < layout_->batches().size(); ++b)
    for (std::size_t d : layout_->batches()[b].ordinates) batch_of_[d] = static_cast<int>(b);
  // With refraction each stage is split further into colours of batches that share no
  // direction face, swept one colour after another so that a batch reads this sweep's psi
  // from the colours before it (Gauss-Seidel across batches), while the batches of one
  // colour run concurrently without a race.
  for (const auto& stage : layout_->stages()) {
    std::vector<std::vector<std::size_t>> colours;
    for (std::size_t b : stage) {
      std::size_t c = 0;
      while (refraction_ && c < colours.size() &&
             std::any_of(colours[c].begin(), colours[c].end(), [&](std::size_t other) {
               return problem.refraction->couples(batch_of_, static_cast<int>(b),
                                                  static_cast<int>(other));
             }))
        ++c;
      if (c == colours.size()) colours.emplace_back();
      colours[c].push_back(b);
    }
    for (const auto& colour : colours) stage_groups_.push_back(interface_groups(colour));
  }
  if (ranks_) {
    // The same pipeline on every rank: from the widest rank's threads and largest block.
    widest_threads_ = static_cast<std::size_t>(linear::max_over_ranks(threads));
    largest_block_cells_ =
        static_cast<std::size_t>(linear::max_over_ranks(static_cast<double>(grid_.cell_count())));
  }
}

int SweepPlan::octant_code(const SweepBatch& batch) {
  return (batch.positive[0] ? 1 : 0) | (batch.positive[1] ? 2 : 0) | (batch.positive[2] ? 4 : 0);
}

std::vector<std::vector<std::size_t>> SweepPlan::interface_groups(
    const std::vector<std::size_t>& stage) const {
  if (!ranks_) return {stage};
  // One group per sweep direction, in the order this rank's upwind ranks finish them:
  // by the number of ranks upwind of it (then by direction, the same on every rank). A
  // rank waits only on groups of fewer ranks upwind, so no cycle of waits can form.
  const RankFaces& r = *ranks_;
  const auto& batches = layout_->batches();
  const int dim = grid_.dimension();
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

std::size_t SweepPlan::pipeline_tasks(std::size_t group_unknowns) const {
  // KBA's trade: a sweep of T tasks per group takes about (8 T + F)(w / T + o), with w a
  // group's work, o what a task costs besides (its messages, copies and fork-join: 40-70
  // us measured on the CI machine) and F the pipeline fill in tasks: the ranks upwind of
  // the far corner less the one that the groups' order hides (1 x 2 and 2 x 2 grids
  // overlap fully, scripts/kba-model). Best at T = sqrt(F w / (8 o)). The same on every
  // rank: w from the largest block.
  const RankFaces& r = *ranks_;
  int fill = -1;
  for (int a = 0; a < grid_.dimension(); ++a) fill += r.ranks[static_cast<std::size_t>(a)] - 1;
  if (fill <= 0) return 1;
  const double work = static_cast<double>(group_unknowns) *
                      static_cast<double>(largest_block_cells_) * kGrindSeconds;
  const double best = std::sqrt(static_cast<double>(fill) * work / (8.0 * kTaskSeconds));
  return static_cast<std::size_t>(std::clamp(std::round(best), 1.0, 64.0));
}

SweepPlan::Pipeline SweepPlan::pipeline_of(const std::vector<std::size_t>& group,
                                           std::size_t bins) const {
  const SweepBatch& first = layout_->batches()[group[0]];
  Pipeline p;
  p.items = group.size() * bins;
  p.ascending = first.positive[grid_.dimension() - 1];
  std::size_t unknowns = 0;  // per cell
  for (std::size_t b : group) unknowns += bins * layout_->batches()[b].ordinates.size();
  p.per_task = items_per_task(p.items, unknowns);
  p.slabs = slab_count(p.items, unknowns);
  return p;
}

std::size_t SweepPlan::items_per_task(std::size_t items, std::size_t group_unknowns) const {
  if (!ranks_) return items;
  const int asked = ranks_->pipeline_items;
  if (asked >= 0) return asked == 0 ? items : static_cast<std::size_t>(asked);
  // At least one item per thread; the rest of the tasks are slabs (slab_count).
  const std::size_t tasks = pipeline_tasks(group_unknowns);
  return std::max(widest_threads_, (items + tasks - 1) / tasks);
}

std::size_t SweepPlan::slab_count(std::size_t items, std::size_t group_unknowns) const {
  const int dim = grid_.dimension();
  if (!ranks_ || refraction_ || dim == 1) return 1;  // a refracting batch sweeps whole
  const std::size_t cells = grid_.cells(dim - 1);
  const int asked = ranks_->pipeline_slabs;
  if (asked > 0) return std::min(cells, static_cast<std::size_t>(asked));
  // The tasks the items do not make, in slabs at least kSlabCells thick.
  const std::size_t per_task = items_per_task(items, group_unknowns),
                    tasks = (items + per_task - 1) / per_task;
  const std::size_t wanted = (pipeline_tasks(group_unknowns) + tasks - 1) / tasks;
  return std::max<std::size_t>(1, std::min(cells / kSlabCells, wanted));
}

SweepPlan::Slab SweepPlan::slab_of(std::size_t s, std::size_t slabs, bool ascending) const {
  const std::size_t cells = grid_.cells(grid_.dimension() - 1), k = ascending ? s : slabs - 1 - s;
  return {k * cells / slabs, (k + 1) * cells / slabs - k * cells / slabs};
}

std::pair<std::size_t, std::size_t> SweepPlan::face_portion(int axis, const Slab& slab, bool in,
                                                            bool ascending) const {
  const mesh::StructuredGrid& grid = grid_;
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

}  // namespace ordinate
