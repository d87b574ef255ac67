#include "solver/core/block_exchange.hpp"

#include <algorithm>
#include <span>

#include "solver/linear/ranks.hpp"
#include "solver/problem/boundary_conditions.hpp"
#include "solver/problem/phase_space.hpp"

namespace ordinate {

BlockExchange::BlockExchange(const TransportProblem& problem, const SweepPlan& plan)
    : grid_(problem.grid),
      quad_(problem.quadrature),
      ranks_(*problem.ranks),
      plan_(plan),
      bins_(problem.bins.count()) {
  for (int f = 0; f < 2 * grid_.dimension(); ++f) {
    const std::size_t n = bins_ * quad_.size() * BoundaryConditions::face_cells(grid_, f / 2);
    const auto i = static_cast<std::size_t>(f);
    if (ranks_.interface(f)) {
      interface_inflow_[i].assign(n, 0.0);
      interface_outflow_[i].assign(n, 0.0);
    } else if (ranks_.wrapped(f)) {
      wrap_outflow_[i].assign(n, 0.0);
    }
  }
}

void BlockExchange::cross(std::size_t g, const SweepBatch& batch,
                          const std::array<double*, 3>& faces, const SweepPlan::Slab& slab,
                          bool in) {
  const int L = batch.lanes(), real = batch.real_lanes(), dim = grid_.dimension();
  const std::size_t nd = quad_.size();
  for (int a = 0; a < dim; ++a) {
    const int f = 2 * a + (batch.positive[a] == in ? 0 : 1);
    if (!ranks_.interface(f)) continue;
    const auto [first, count] = plan_.face_portion(a, slab, in, batch.positive[dim - 1]);
    const std::size_t n = BoundaryConditions::face_cells(grid_, a);
    std::vector<double>& across = in ? interface_inflow_[static_cast<std::size_t>(f)]
                                     : interface_outflow_[static_cast<std::size_t>(f)];
    for (int l = 0; l < real; ++l) {
      double* row = across.data() + PhaseShape{bins_, nd, n}.row(g, batch.ordinates[l]);
      for (std::size_t i = first; i < first + count; ++i)
        if (in)
          faces[a][SweepLayout::face_index(i, l, L)] = row[i];
        else
          row[i] = faces[a][SweepLayout::face_index(i, l, L)];
    }
  }
}

void BlockExchange::keep_wrapped(int face, std::size_t g, std::size_t d,
                                 std::span<const double> values) {
  std::copy(values.begin(), values.end(),
            wrap_outflow_[static_cast<std::size_t>(face)].data() +
                PhaseShape{bins_, quad_.size(), values.size()}.row(g, d));
}

template <class F>
void BlockExchange::for_each_task_slot(const std::vector<std::size_t>& group, std::size_t g_begin,
                                       const SweepPlan::Pipeline& p, std::size_t task,
                                       F&& f) const {
  // Items are (bin, batch) pairs, bin-major, as the sweep takes them; the same order on
  // both sides of a face.
  for (std::size_t item = task * p.per_task; item < std::min(p.items, (task + 1) * p.per_task);
       ++item)
    for (std::size_t d : plan_.batches()[group[item % group.size()]].ordinates)
      f(g_begin + item / group.size(), d);
}

void BlockExchange::post_receives(const std::vector<std::size_t>& group, std::size_t g_begin,
                                  const SweepPlan::Pipeline& p, int tag) {
  const RankFaces& r = ranks_;
  const mesh::StructuredGrid& grid = grid_;
  const SweepBatch& first = plan_.batches()[group[0]];
  std::size_t posted = 0;
  for (std::size_t task = 0; task * p.per_task < p.items; ++task) {
    std::size_t slots = 0;
    for_each_task_slot(group, g_begin, p, task, [&](std::size_t, std::size_t) { ++slots; });
    for (std::size_t s = 0; s < p.slabs; ++s)
      for (int a = 0; a < grid.dimension(); ++a) {
        const int f = 2 * a + (first.positive[a] ? 0 : 1);
        const std::size_t count =
            plan_.face_portion(a, plan_.slab_of(s, p.slabs, p.ascending), true, p.ascending).second;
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

void BlockExchange::receive_task(const std::vector<std::size_t>& group, std::size_t g_begin,
                                 const SweepPlan::Pipeline& p, std::size_t task, std::size_t s) {
  const mesh::StructuredGrid& grid = grid_;
  const std::size_t nd = quad_.size();
  const SweepPlan::Slab slab = plan_.slab_of(s, p.slabs, p.ascending);
  for (Inbox& in : inbox_) {
    if (in.task != task || in.slab != s) continue;
    linear::wait_for_receive(in.handle);
    const std::size_t n = BoundaryConditions::face_cells(grid, in.face / 2);
    const auto [begin, count] = plan_.face_portion(in.face / 2, slab, true, p.ascending);
    const double* m = in.values.data();
    std::vector<double>& face = interface_inflow_[static_cast<std::size_t>(in.face)];
    for_each_task_slot(group, g_begin, p, task, [&](std::size_t g, std::size_t d) {
      std::copy(m, m + count, face.data() + PhaseShape{bins_, nd, n}.index(g, d, begin));
      m += count;
    });
  }
}

void BlockExchange::send_task(const std::vector<std::size_t>& group, std::size_t g_begin,
                              const SweepPlan::Pipeline& p, std::size_t task, std::size_t s,
                              int tag) {
  const RankFaces& r = ranks_;
  const mesh::StructuredGrid& grid = grid_;
  const std::size_t nd = quad_.size();
  const SweepBatch& first = plan_.batches()[group[0]];
  const SweepPlan::Slab slab = plan_.slab_of(s, p.slabs, p.ascending);
  for (int a = 0; a < grid.dimension(); ++a) {
    const int f = 2 * a + (first.positive[a] ? 1 : 0);
    const auto [begin, count] = plan_.face_portion(a, slab, false, p.ascending);
    if (!r.interface(f) || count == 0) continue;
    const std::size_t n = BoundaryConditions::face_cells(grid, a);
    const std::vector<double>& face = interface_outflow_[static_cast<std::size_t>(f)];
    std::vector<double> message;
    message.reserve(count * (p.per_task * first.ordinates.size()));
    for_each_task_slot(group, g_begin, p, task, [&](std::size_t g, std::size_t d) {
      const double* slot = face.data() + PhaseShape{bins_, nd, n}.index(g, d, begin);
      message.insert(message.end(), slot, slot + count);
    });
    linear::send_to(r.neighbour[static_cast<std::size_t>(f)], tag, message);
  }
}

void BlockExchange::exchange_wrapped_faces(BoundaryConditions& boundaries) {
  // Lagged a pass, as the whole grid's periodic inflow is: the rank at the axis's other
  // end stores this pass's outflow through its face as the next pass's inflow through the
  // opposite one. Only the ordinates leaving through the face travel.
  const RankFaces& r = ranks_;
  const mesh::StructuredGrid& grid = grid_;
  const auto& quad = quad_;
  const std::size_t nb = bins_, nd = quad.size();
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
          const double* slot =
              wrap_outflow_[static_cast<std::size_t>(f)].data() + PhaseShape{nb, nd, n}.row(g, d);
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
          boundaries.record_outflow(f ^ 1, g, d, std::span<const double>(m, n));
          m += n;
        }
  }
  linear::wait_for_sends();
}

}  // namespace ordinate
