#pragma once
// What one transport solve is given: the problem's pieces and the solver's options.

#include <array>
#include <vector>

#include "mesh/grid.hpp"
#include "quadrature/product_quadrature.hpp"
#include "solver/problem/boundary_conditions.hpp"
#include "solver/problem/materials.hpp"
#include "solver/problem/scene.hpp"

namespace ordinate {

class Refraction;

struct SolverOptions {
  SpatialScheme scheme = SpatialScheme::step;
  double tolerance = 1e-8;
  int max_iterations = 1000;
  int scattering_order = 8;
  int threads = 1;
  Acceleration acceleration = Acceleration::automatic;
  int krylov_restart = 30;
  std::vector<double> redistribution;  // [from bin][to bin], empty: elastic
};

/// The implicit time derivative of one step, a0 psi^{n+1} / (v dt) - history, as a
/// removal added to sigma_t and an angular source. Absent for steady problems.
struct TimeTerm {
  std::vector<double> removal;  // [bin][cell] a0 / (v dt), plus the frequency-shift loss
  std::vector<double> source;   // [bin][ordinate][cell] history / (v dt), plus directional emission
  std::vector<double>* angular_flux =
      nullptr;  // [bin][ordinate][cell] psi^{n+1}, written by the output sweep
  /// Frequency shift (a time-dependent index): bin g gains gain_from_above[g][c] psi of
  /// bin g+1 and gain_from_below[g][c] psi of bin g-1 (same direction and cell); the
  /// matching losses are part of `removal`. Empty: no shift.
  std::vector<double> gain_from_above, gain_from_below;
  bool shifts() const { return !gain_from_above.empty(); }
};

/// A block of a grid split across ranks: the rank across each face (-1: the domain's own
/// boundary) and the rank's place in the process grid. The sweep takes an interface
/// face's inflow from that rank and sends it its outflow (solver/app/distributed.hpp).
struct RankFaces {
  std::array<int, 6> neighbour{-1, -1, -1, -1, -1, -1};
  std::array<int, 3> coordinate{0, 0, 0}, ranks{1, 1, 1};
  // The whole domain's direction groups and stages (its reflective faces order them):
  // every block sweeps in that order, so that all ranks pass the same faces in the same
  // messages, whichever of the domain's faces their block touches.
  std::vector<std::vector<std::size_t>> sweep_groups, sweep_stages;
  // The decomposition (cells of each rank row along each axis) and the domain's largest
  // side, for the solves that span the ranks (solver/core/diffusion_ranks.hpp).
  std::array<std::vector<std::size_t>, 3> cells_per_rank;
  double domain_extent = 0.0;
  int pipeline_items =
      -1;  // the sweep's (bin, batch) items between messages (Scene::pipeline_items)
  int pipeline_slabs =
      -1;  // slabs of cells along the last axis, each sent on (Scene::pipeline_slabs)
  // A periodic face of the domain on an axis split across ranks: the rank at the axis's
  // other end, whose outflow through the opposite face is this face's inflow one pass
  // late, as the whole grid's periodic inflow is; -1: none.
  std::array<int, 6> wrap{-1, -1, -1, -1, -1, -1};
  std::array<bool, 3> periodic{false, false, false};  // the domain's periodic axes
  bool interface(int face) const { return neighbour[static_cast<std::size_t>(face)] >= 0; }
  bool wrapped(int face) const { return wrap[static_cast<std::size_t>(face)] >= 0; }
};

/// What the problem consists of; the solver holds references, the caller owns them.
struct TransportProblem {
  const mesh::StructuredGrid& grid;
  const quadrature::ProductQuadrature& quadrature;
  const FrequencyBins& bins;
  const MaterialFields& materials;
  BoundaryConditions& boundaries;
  const TimeTerm* time = nullptr;
  const Refraction* refraction = nullptr;  // graded index: angular redistribution
  /// First-collision runs: the traced uncollided G [bin][cell]; the emission is then
  /// replaced by its first scattering (solver/terms/first_collision_source.hpp).
  const std::vector<double>* uncollided = nullptr;
  const RankFaces* ranks = nullptr;  // a block of a distributed run; null: the whole grid
  /// The deck's tables of registered terms (solver/terms/registry.hpp); null: none.
  const std::vector<DeckTermTable>* deck_terms = nullptr;
  /// The output sweep maps each boundary face's partial fluxes per face cell
  /// (FaceCurrents::inflow_map, outflow_map: [output] wall_maps).
  bool wall_maps = false;
};

}  // namespace ordinate
