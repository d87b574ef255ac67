#pragma once
// The radiance arriving at a point along one backward curved ray: the general solution of
// the transport equation along the ray in L~ = L / eta^2 (the index alone leaves it
// unchanged),
//   L~(start) = integral_0^S e^(-tau(0, t)) q~(t) dt + e^(-tau(0, S)) L~_wall,
// t the distance travelled back from the start, q~ a per-cell source of L~ (what the
// caller integrates: emission, in-scatter), exact for the grid's piecewise-constant
// fields: each cell crossed adds q~ / sigma_t (1 - e^(-sigma_t l)) times the transmittance
// so far. The ray ends on a wall (an isotropic one sends L_wall / eta_w^2 when walls are
// counted; vacuum and beam faces nothing) or where the transmittance falls below kOpaque;
// reflective faces mirror it. What the caller gets is L = eta(start)^2 L~ per bin.

#include <cstddef>
#include <glm/vec3.hpp>
#include <memory>
#include <vector>

#include "mesh/grid.hpp"
#include "solver/problem/boundary_conditions.hpp"
#include "solver/problem/materials.hpp"
#include "solver/problem/scene.hpp"
#include "solver/rays/ray_path.hpp"

namespace ordinate::rays {

inline constexpr double kOpaque = 1e-12;  // transmittance below which a ray stops

/// q~ per [bin][cell] for RayRadiance from a solved scene: (emission + sigma_s G / 4 pi) /
/// eta^2, the emission left out where it was traced separately (`emission` false).
std::vector<double> solved_source(const MaterialFields& m, const std::vector<double>& bin_G,
                                  bool emission);

class RayRadiance {
 public:
  /// `source` [bin][cell]: q~, the source of L / eta^2 per cell; `walls`: whether the
  /// isotropic walls' radiance is counted where a ray ends.
  RayRadiance(const Scene& scene, const mesh::StructuredGrid& grid, const MaterialFields& m,
              const FrequencyBins& bins, const BoundaryConditions& boundaries,
              std::vector<double> source, bool walls);

  /// One thread's tracers (one per bin where the index depends on frequency).
  class Tracers {
   public:
    explicit Tracers(const RayRadiance& of);
    std::size_t paths() const { return tracers_.size(); }
    const RayTracer& tracer(std::size_t p) const { return *tracers_[p]; }
    const PointIndex& index(std::size_t p) const { return *indices_[p]; }

   private:
    std::vector<std::unique_ptr<PointIndex>> indices_;
    std::vector<std::unique_ptr<RayTracer>> tracers_;
  };

  struct Seen {
    std::size_t steps = 0;
    bool too_long = false;
  };
  /// L per bin at `start` (inside the domain or on its boundary) looking along `direction`
  /// (the photons travel the other way), into out[bin].
  Seen along(const Tracers& tracers, const glm::dvec3& start, const glm::dvec3& direction,
             double* out) const;
  std::size_t bins() const { return bins_.count(); }

 private:
  const Scene& scene_;
  const mesh::StructuredGrid& grid_;
  const MaterialFields& materials_;
  const FrequencyBins& bins_;
  const BoundaryConditions& boundaries_;
  std::vector<double> sigma_t_, source_;
  std::array<FaceKind, 6> faces_{};
  bool walls_;
};

}  // namespace ordinate::rays
