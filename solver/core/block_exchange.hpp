#pragma once
// The faces a block of a distributed run shares with its neighbours: per face across
// ranks [bin][ordinate][face cell] the inflow received and the outflow to send, moved in
// the KBA pipeline's messages (a task's items, slab by slab, in the order both sides
// sweep them), and the periodic faces whose other end is another rank's, exchanged once
// per pass (lagged a pass, as the whole grid's periodic inflow is).

#include <array>
#include <cstddef>
#include <span>
#include <vector>

#include "solver/core/sweep_plan.hpp"
#include "solver/problem/transport_problem.hpp"

namespace ordinate {

class BlockExchange {
 public:
  BlockExchange(const TransportProblem& problem, const SweepPlan& plan);

  /// Posts all the receives of a direction group's tasks and slabs (at the group's start,
  /// so later faces arrive while earlier ones are swept).
  void post_receives(const std::vector<std::size_t>& group, std::size_t g_begin,
                     const SweepPlan::Pipeline& p, int tag);
  /// Waits for the inflow of one (task, slab) and stores it in the interface inflow.
  void receive_task(const std::vector<std::size_t>& group, std::size_t g_begin,
                    const SweepPlan::Pipeline& p, std::size_t task, std::size_t slab);
  /// Sends the outflow of one (task, slab) downwind.
  void send_task(const std::vector<std::size_t>& group, std::size_t g_begin,
                 const SweepPlan::Pipeline& p, std::size_t task, std::size_t slab, int tag);
  /// Copies the slab's faces across ranks between a batch's sweep faces [axis][face
  /// cell][lane] and the exchange buffers: in, the received inflow; out, the outflow.
  void cross(std::size_t g, const SweepBatch& batch, const std::array<double*, 3>& faces,
             const SweepPlan::Slab& slab, bool in);
  /// Keeps a pass's outflow through a wrapped face for the rank at the axis's other end.
  void keep_wrapped(int face, std::size_t g, std::size_t d, std::span<const double> values);
  /// At a pass's end: sends the kept outflow of wrapped faces and records what arrives
  /// as the next pass's inflow (BoundaryConditions::record_outflow of the opposite face).
  void exchange_wrapped_faces(BoundaryConditions& boundaries);

 private:
  /// f(g, d) for every bin and ordinate of task `task` of a group, in the messages' order.
  template <class F>
  void for_each_task_slot(const std::vector<std::size_t>& group, std::size_t g_begin,
                          const SweepPlan::Pipeline& p, std::size_t task, F&& f) const;

  const mesh::StructuredGrid& grid_;
  const quadrature::ProductQuadrature& quad_;
  const RankFaces& ranks_;
  const SweepPlan& plan_;
  std::size_t bins_;
  std::array<std::vector<double>, 6> interface_inflow_, interface_outflow_, wrap_outflow_;
  struct Inbox {
    int face = 0;
    std::size_t task = 0, slab = 0, handle = 0;
    std::vector<double> values;
  };
  std::vector<Inbox> inbox_;  // the group's posted receives (buffers kept from sweep to sweep)
};

}  // namespace ordinate
