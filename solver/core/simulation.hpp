#pragma once
// A scene turned into the objects the solver works on: grid, directions, bins,
// evaluated materials, boundary conditions and the effects they imply.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "mesh/grid.hpp"
#include "quadrature/product_quadrature.hpp"
#include "solver/core/balance.hpp"
#include "solver/core/effects.hpp"
#include "solver/core/first_collision.hpp"
#include "solver/core/moments.hpp"
#include "solver/core/problem_size.hpp"
#include "solver/core/transport_solver.hpp"
#include "solver/problem/boundary_conditions.hpp"
#include "solver/problem/materials.hpp"
#include "solver/problem/scene.hpp"
#include "solver/terms/refraction.hpp"

namespace ordinate {

/// Evaluates every field of the scene slab by slab (layers of the grid's last axis, each
/// slab's fields at most `slab_bytes`), keeping nothing, so that validating a scene costs
/// one slab's memory whatever its size: once, or, where a transient's field uses t, at
/// `samples` + 1 times across the run. Throws MaterialError naming the deck line and
/// value (and the time).
void validate_fields(const Scene& scene, int samples,
                     std::size_t slab_bytes = std::size_t{64} << 20);

class Simulation {
 public:
  /// Throws MaterialError (naming the deck line) when a field evaluates badly.
  Simulation(const Scene& scene, int threads);
  /// The same, reusing `traced`, another simulation's computed first-collision source,
  /// where this scene traces one on the same grid and bins (the uncollided flux does not
  /// depend on the quadrature): the error estimate's angle companions. The other
  /// simulation must outlive this one.
  Simulation(const Scene& scene, int threads, std::shared_ptr<FirstCollision> traced);
  Simulation(const Simulation&) = delete;  // the boundary conditions refer to members
  Simulation& operator=(const Simulation&) = delete;

  const Scene& scene() const { return scene_; }
  const mesh::StructuredGrid& grid() const { return grid_; }
  const quadrature::ProductQuadrature& quadrature() const { return quadrature_; }
  const FrequencyBins& bins() const { return bins_; }
  const MaterialFields& materials() const { return materials_; }
  const BoundaryConditions& boundaries() const { return *boundaries_; }
  const std::vector<Effect>& effects() const { return effects_; }
  /// Things a run does that a user would likely not want (bins that miss most of the
  /// emission the temperatures imply, say): printed by check and run, kept in summary.json.
  const std::vector<std::string>& warnings() const { return warnings_; }
  /// Which ordinates carry each beam, and how far their net direction is from the one asked.
  std::vector<std::string> beams() const { return boundaries_->describe_beams(); }
  ProblemSize size() const;
  /// What of this scene sets the arrays a solve holds (the same at any resolution of it).
  MemoryDrivers memory_drivers() const;
  /// The size of the same scene on one block of its grid (a rank's share).
  ProblemSize size_of_block(const mesh::StructuredGrid& block) const;
  /// This scene is one rank's block of a distributed run: its solves exchange the faces
  /// across `faces` with the neighbouring ranks (solver/app/distributed.hpp).
  void set_rank_faces(const RankFaces& faces) { rank_faces_ = faces; }
  bool distributed() const { return rank_faces_.has_value(); }
  const SolverOptions& options() const { return options_; }

  SolveResult solve(const IterationObserver& observer = {}) { return solve(nullptr, observer); }
  /// Physical moments (G, u, n, F, P) of a solve's raw output moments.
  MomentFields moments(const std::vector<double>& raw) const {
    return moments(raw, scene_.per_bin_moments);
  }
  /// The same with each bin's G and u kept (line-outs and spectra) or not.
  MomentFields moments(const std::vector<double>& raw, bool per_bin) const;
  const Refraction* refraction() const { return refraction_.get(); }
  /// The traced uncollided flux of the volume sources, when the scene uses it.
  const FirstCollision* first_collision() const { return first_collision_.get(); }
  std::shared_ptr<FirstCollision> shared_first_collision() const { return first_collision_; }
  /// A distributed run's first-collision source (solver/app/distributed.cpp): the whole
  /// scene traces its uncollided flux (trace_first_collision: every rank traces a share
  /// of the targets, all get the whole field), each block
  /// takes its cells' share (G_u [bin][cell]) and the beams and walls it traces, and rank 0
  /// adds the uncollided part to the gathered collided result (add_first_collision).
  void trace_first_collision() const { first_collision_->compute(options_.threads, true); }
  /// The run's threads (--threads).
  int threads() const { return options_.threads; }
  void take_uncollided(std::vector<double> block_G, bool beams, bool walls);
  void add_first_collision(SolveResult& collided) const;
  /// True when a field depends on t: materials then follow the time levels.
  bool time_dependent_fields() const;
  /// The boundaries again at time t (the index's wall values, or a face value in t, moved).
  void rebuild_boundaries(double t);
  /// Re-evaluates the materials (and what depends on the index) at time t.
  void set_time(double t);
  /// Evaluates the fields that depend on t at `samples` + 1 times across the run and
  /// throws MaterialError naming the deck line, the value and the time where one is
  /// invalid (a cross section going negative at t = 1.5, say): refused before it starts.
  void check_fields_over_time(int samples) const;
  /// One solve with the implicit time term of a step (null: steady), from `initial`
  /// scattering moments where given (TransportSolver::solve).
  SolveResult solve(const TimeTerm* time, const IterationObserver& observer,
                    const std::vector<double>* initial = nullptr);

 private:
  Scene scene_;
  mesh::StructuredGrid grid_;
  quadrature::ProductQuadrature quadrature_;
  FrequencyBins bins_;
  MaterialFields materials_;
  std::unique_ptr<BoundaryConditions> boundaries_;
  std::unique_ptr<Refraction> refraction_;           // only for a graded index
  std::shared_ptr<FirstCollision> first_collision_;  // traced uncollided flux, when on
  bool first_collision_traced_ = false;   // given already computed: solves do not trace again
  std::vector<double> block_uncollided_;  // a block's G_u [bin][cell] (take_uncollided)
  std::optional<RankFaces> rank_faces_;
  /// A block of a distributed run whose index moves: the faces shared with other ranks'
  /// blocks take their mean eta^2 at the current time (exchanged with those ranks).
  void share_face_index();
  bool index_graded_across_ranks() const;
  bool gather_probes_ = false;  // probes by final gather (core/probe_gather.hpp)
  mutable std::shared_ptr<struct GatherCache>
      gather_cache_;                       // of the last solution's probes  // a block's: the
                                           // whole domain's index varies in space
  static constexpr int kIndexTag = 32700;  // + axis: above the sweeps' tags (turn * 8 + octant)
  std::vector<Effect> effects_;
  std::vector<std::string> warnings_;
  SolverOptions options_;
};

}  // namespace ordinate
