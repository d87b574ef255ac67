#pragma once
// First-collision source: the radiation that volume sources emit is split into the part
// that has not yet collided, computed by ray tracing (solver/core/uncollided.hpp, no ray
// effects), and the rest, which discrete ordinates solve with the first-collision
// source in place of the emission:
//   L = L_u + L_c,  omega . grad L_c + sigma_t L_c = sigma_s (G_c + G_u) / 4 pi   (isotropic)
// G, F and P are the sums of both parts; at probes and line points the uncollided part
// is evaluated at the point itself, not interpolated between cell centres.
// Beams are traced too: back from each point along the beam's direction (and its mirror
// images across reflective faces) to the face it enters by; and isotropic walls, as
// surface sources integrated like the volume ones.
//
// Where: 3D grids, steady scenes, straight rays (no graded index), isotropic emission and
// scattering with coefficients that do not depend on direction; faces vacuum, isotropic
// or beam, or reflective on at most one side per axis (images). In a graded index and in
// 1D and 2D grids, beams alone (no volume sources or isotropic walls to trace): forward
// along curved rays with track-length deposition of cell averages
// (solver/rays/beam_deposition.hpp); a probe's uncollided part is then its cell's. `auto` turns it
// on where ray effects are expected: sources in at most kLocalizedFraction of the cells and the
// median cell optically thin (sigma_t dx <= kThinCell), with the numbers in the report.

#include <array>
#include <chrono>
#include <cstddef>
#include <glm/vec3.hpp>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "mesh/grid.hpp"
#include "solver/core/moments.hpp"
#include "solver/core/uncollided.hpp"
#include "solver/problem/boundary_conditions.hpp"
#include "solver/problem/materials.hpp"
#include "solver/problem/scene.hpp"
#include "solver/rays/beam_deposition.hpp"

namespace ordinate {

struct FirstCollisionDecision {
  bool on = false;
  bool possible = false;  // false: the scene excludes it (the reason says why)
  std::string reason;
};

inline constexpr double kLocalizedFraction = 0.01;
/// Probe and line points (what users compare) get this fraction of the cell tolerance.
inline constexpr double kPointToleranceFactor = 0.1;
inline constexpr double kThinCell = 1.0;

FirstCollisionDecision decide_first_collision(const Scene& scene, const MaterialFields& m,
                                              bool graded_index);

class FirstCollision {
 public:
  /// `curved`: beams along curved rays by deposition (a graded index, or a 1D or 2D grid).
  FirstCollision(const Scene& scene, const mesh::StructuredGrid& grid, const MaterialFields& m,
                 const FrequencyBins& bins, const BoundaryConditions& boundaries,
                 bool curved = false);

  /// Traces the uncollided field at every cell centre and boundary face centre (each solve
  /// again, so that what a solve costs includes it). `across_ranks`: every rank of a
  /// distributed run calls it, each tracing every rank_count-th target (round robin:
  /// targets near the sources cost more), and the sums make the whole field on every
  /// rank — the same values as one process traces, each target traced once.
  void compute(int threads, bool across_ranks = false);
  /// Uncollided G at cell centres [bin][cell]: what the first-collision source scatters.
  const std::vector<double>& cell_G() const { return cell_G_; }
  /// Uncollided raw moments at cell centres [bin][cell][10], the output sweep's layout.
  const std::vector<double>& cell_moments() const { return cell_moments_; }
  const mesh::StructuredGrid& grid() const { return grid_; }
  std::size_t bins() const { return bins_; }
  /// Uncollided photons leaving through face f in bin g (face-centre rule).
  double outflow(int face, std::size_t bin) const {
    return outflow_[static_cast<std::size_t>(face)][bin];
  }
  /// Raw moments at a point, [bin][10].
  std::vector<double> moments_at(const glm::dvec3& x) const;
  /// Photons the traced beams and walls bring in through face f in bin g.
  double inflow(int face, std::size_t bin) const;
  bool traces_beams() const { return !beams_.empty(); }
  bool traces_walls() const { return !walls_.empty(); }

  double seconds() const { return seconds_; }
  /// Relative quadrature tolerances of G_u at cell and face centres, and at points.
  double cell_tolerance() const { return tolerance_; }
  double point_tolerance() const { return kPointToleranceFactor * tolerance_; }
  std::size_t rays() const { return rays_; }        // traced by compute()
  std::size_t targets() const { return targets_; }  // points compute() evaluated
  std::size_t boxes() const { return integrator_.boxes(); }
  /// The curved beams' deposition, when it traces them (null: straight rays).
  const rays::BeamDeposition* deposition() const { return deposition_.get(); }

 private:
  const mesh::StructuredGrid& grid_;
  std::size_t bins_;
  std::vector<double> sigma_t_, source_;
  std::array<bool, 6> mirror_{};
  std::vector<UncollidedWall> walls_;  // before integrator_, which is built from it
  UncollidedIntegrator integrator_;
  std::vector<double> cell_G_, cell_moments_;
  std::array<std::vector<double>, 6> outflow_;
  double tolerance_;
  struct Beam {
    int face;
    glm::dvec3 direction;  // unit, into the domain
    double flux;           // spectral normal flux, times each bin's width
    std::optional<std::pair<glm::dvec3, glm::dvec3>> window;
  };
  std::vector<Beam> beams_;
  std::unique_ptr<rays::BeamDeposition> deposition_;
  std::vector<double> bin_width_;
  void compute_deposition(int threads, std::chrono::steady_clock::time_point t0);
  /// Adds the uncollided beams at x; skip_inward_through >= 0: leaves out photons that
  /// cross that face inward (at a face's own points, only what leaves counts).
  void add_beams_at(const glm::dvec3& x, double* out, int skip_inward_through = -1) const;
  std::size_t rays_ = 0, targets_ = 0;
  double seconds_ = 0.0;
};

/// The uncollided part of a run's moments, evaluated exactly at points (MomentFields).
struct ExactPart {
  MomentFields at_cells;  // the uncollided moments at cell centres (already in the totals)
  std::shared_ptr<const FirstCollision> source;
  std::vector<double> group_index;  // [bin][cell]
  const FrequencyBins* bins = nullptr;
  PhysicalConstants constants;
  bool per_bin = false;
  /// The uncollided moments at x as a one-cell MomentFields; each point is traced once
  /// (a run asks for its probes in the summary, the spectra and the reference check).
  MomentFields at(const mesh::StructuredGrid& grid, const glm::dvec3& x) const;

 private:
  mutable std::map<std::array<double, 3>, MomentFields> traced_;
};

}  // namespace ordinate
