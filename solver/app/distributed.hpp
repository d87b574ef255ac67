#pragma once
// A run split across MPI ranks: each rank solves (or steps) one block of the grid (PETSc's
// DMDA decides the blocks, or the deck's [parallel] ranks), its sweeps taking the inflow
// across block faces from the upwind ranks and sending them their outflow, octant by
// octant (a coarse KBA pipeline: a rank starts a direction group once its upwind ranks
// have swept it). Reductions keep every rank's decisions the same; rank 0 gathers the
// moments and face currents and writes the run's output with the whole scene.

#include <array>
#include <filesystem>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "solver/core/simulation.hpp"
#include "solver/linear/decomposition.hpp"

namespace ordinate::app {

/// What a distributed run cannot do yet, refused before it starts.
struct DistributedRefused : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Throws DistributedRefused, naming the first effect or option of `sim` (the whole
/// scene) that is not yet distributed, or not on the decomposition `d`. The same verdict
/// on every rank.
void check_distributable(const Simulation& sim, const linear::Decomposition& d);

/// This rank's block of a distributed run (every rank builds its own together): the
/// scene cut to the block's cells, its faces across ranks exchanged in every sweep.
class RankBlock {
 public:
  RankBlock(const Simulation& whole, int threads);
  Simulation& simulation() { return *part_; }
  const linear::Decomposition& decomposition() const { return decomposition_; }
  /// Every rank's block field [outer][cell][inner] (moments: [bin][cell][moment]; the
  /// radiance: [bin][ordinate][cell], inner 1) in the whole grid's layout, on rank 0
  /// (empty elsewhere). Every rank calls it.
  std::vector<double> gather(const std::vector<double>& block_field, std::size_t inner) const;
  /// This rank's block of a whole-grid field [outer][cell][inner].
  std::vector<double> block_of(const std::vector<double>& whole_field, std::size_t inner) const;
  /// Time level `step` as DIR/NAME_NNNN.pvti: every rank writes its block's piece from
  /// its moments [bin][cell][moment], rank 0 the .pvti once all are written. Every rank
  /// calls it; returns the .pvti's file name.
  std::string write_pieces(const std::filesystem::path& dir, int step, double time,
                           const std::vector<double>& block_moments) const;

 private:
  /// The first cell and the cell counts of rank r's block.
  std::pair<std::array<std::size_t, 3>, std::array<std::size_t, 3>> extent(int r) const;
  const Simulation& whole_;
  linear::Decomposition decomposition_;
  std::unique_ptr<Simulation> part_;
};

/// Whether a run on these ranks writes its time levels as pieces (Scene::pieces).
bool writes_pieces(const Scene& scene);

/// The domain faces' currents (and the fixup count) summed over ranks; the balance too.
void sum_faces_over_ranks(SolveResult& result);
Balance sum_over_ranks(const Balance& balance);

/// How a distributed solve went, rank by rank (for summary.json's "parallel").
struct RanksRecord {
  int ranks = 1;
  std::array<int, 3> process_grid{1, 1, 1};
  std::vector<double> cells, sweep_seconds, solve_seconds;  // per rank
  /// The slowest rank's sweep time over the mean: 0 when every rank takes as long.
  double load_imbalance() const;
};

/// Solves `sim`'s scene split across the run's ranks (every rank calls it). On rank 0 the
/// result holds the whole grid's moments and the domain faces' currents, and `record`
/// every rank's share and times; elsewhere the result holds the iteration record only.
/// `with_block`, if given, sees this rank's block and its moments (the first-collision
/// source's uncollided part included) before they are gathered.
using BlockMoments = std::function<void(const RankBlock&, const std::vector<double>&)>;
SolveResult solve_distributed(const Simulation& sim, int threads, const IterationObserver& observer,
                              RanksRecord& record, const BlockMoments& with_block = {});

}  // namespace ordinate::app
