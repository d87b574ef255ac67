#pragma once
// The order of a sweep, decided once per solver: the batches of ordinates (SweepLayout),
// the stages the boundary conditions allow, each stage cut into colours of batches that
// share no direction face (graded index), each colour into the direction groups of a
// distributed run, and for each group the KBA pipeline (tasks of (bin, batch) items and
// slabs of cells along the last axis) that overlaps a block's sweep with its messages.

#include <cstddef>
#include <memory>
#include <utility>
#include <vector>

#include "solver/problem/transport_problem.hpp"
#include "solver/sweep/sweep_layout.hpp"

namespace ordinate {

class SweepPlan {
 public:
  /// `couples_bins`: bins coupled through psi sweep one at a time, so only batches share
  /// out between threads.
  SweepPlan(const TransportProblem& problem, int threads, bool couples_bins);

  const SweepLayout& layout() const { return *layout_; }
  const std::vector<SweepBatch>& batches() const { return layout_->batches(); }
  /// Each ordinate's batch.
  const std::vector<int>& batch_of() const { return batch_of_; }
  /// Stage after stage (colours included), the direction groups swept in turn: the stage
  /// itself, or in a block of a distributed run its groups in the order the upwind ranks
  /// finish them.
  const std::vector<std::vector<std::vector<std::size_t>>>& stage_groups() const {
    return stage_groups_;
  }

  struct Slab {
    std::size_t first = 0, count = 0;  // cells along the last axis
  };
  struct Pipeline {
    std::size_t items = 0, per_task = 0, slabs = 1;  // (bin, batch) items, per task; slabs per task
    bool ascending = true;                           // the last axis swept upward
  };
  /// How a group of batches over `bins` bins is cut into tasks and slabs.
  Pipeline pipeline_of(const std::vector<std::size_t>& group, std::size_t bins) const;
  /// The s-th slab swept (of `slabs`), in the direction of the last axis's travel.
  Slab slab_of(std::size_t s, std::size_t slabs, bool ascending) const;
  /// The whole last axis: the one slab of a serial sweep.
  Slab whole() const { return {0, grid_.cells(grid_.dimension() - 1)}; }
  /// The face cells [first, first + count) of the face on `axis` that a slab's sweep
  /// takes in (or gives out): its layers of the other axes' faces; the last axis's face
  /// whole in the first slab swept (out: the last), else none.
  std::pair<std::size_t, std::size_t> face_portion(int axis, const Slab& slab, bool in,
                                                   bool ascending) const;
  /// The batch's direction as a number 0..7 (one bit per axis travelled upward).
  static int octant_code(const SweepBatch& batch);

 private:
  std::vector<std::vector<std::size_t>> interface_groups(
      const std::vector<std::size_t>& stage) const;
  /// The tasks a group of `group_unknowns` unknowns per cell is best cut into (1: serial).
  std::size_t pipeline_tasks(std::size_t group_unknowns) const;
  std::size_t items_per_task(std::size_t items, std::size_t group_unknowns) const;
  std::size_t slab_count(std::size_t items, std::size_t group_unknowns) const;

  static constexpr std::size_t kSlabCells = 4;     // the thinnest slab chosen
  static constexpr double kGrindSeconds = 1.5e-9;  // per unknown, the sweep (ordinate-bench)
  static constexpr double kTaskSeconds = 5e-5;     // per task besides its sweep (bench-ranks)

  const mesh::StructuredGrid& grid_;
  const RankFaces* ranks_;
  bool refraction_;
  std::unique_ptr<SweepLayout> layout_;
  std::vector<int> batch_of_;
  std::vector<std::vector<std::vector<std::size_t>>> stage_groups_;
  std::size_t widest_threads_ = 1;       // the most threads of any rank
  std::size_t largest_block_cells_ = 0;  // the largest block's cells
};

}  // namespace ordinate
