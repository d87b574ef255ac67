#pragma once
// The uncollided flux of collimated beams along curved rays: forward tracing with
// track-length deposition (the first-collision method for beams in a graded index, and
// in 1D and 2D grids; solver/core/first_collision.hpp).
//
// A beam of normal flux F (per unit face area) entering through a window of a face is
// split into rays, k x k per face cell of the window (k per resolved axis of the face;
// one where the face has none), each at the centre of its patch and carrying the power
// P = F A_patch. Each ray is followed through the index (solver/rays/ray_path.hpp), its
// power falling by e^(-sigma_t l) across each cell; what it leaves in a cell is the
// track-length estimate of the cell's average moments,
//   V_c (G, F, P)_c = sum over rays of  P_in (1 - e^(-sigma_t l)) / sigma_t  (1, w, w w),
// w the ray's direction across the cell (its chord). This is exact for each ray and
// conserves photons to round-off: sigma_t G_c V_c adds up to the power each ray loses, and
// what a ray still carries where it leaves the domain is that face's outflow. Through a
// caustic or a focus the cell averages stay finite, where a point value would not.
//
// The patches are a quadrature of the window: its error is estimated from the same
// deposition with k / 2, as the largest change of a cell's G relative to the largest G,
// and k is doubled from 2 until that estimate is below the tolerance (or the rays would
// exceed kMaxRays, when the estimate is reported as it stands, NaN if there was none).

#include <array>
#include <cstddef>
#include <glm/vec3.hpp>
#include <optional>
#include <utility>
#include <vector>

#include "mesh/grid.hpp"
#include "solver/problem/materials.hpp"
#include "solver/problem/scene.hpp"

namespace ordinate::rays {

struct CollimatedBeam {
  int face;
  glm::dvec3 direction;      // unit, into the domain
  std::vector<double> flux;  // [bin] normal flux through the face, bin-integrated
  std::optional<std::pair<glm::dvec3, glm::dvec3>> window;  // lit box of the face, if any
};

class BeamDeposition {
 public:
  static constexpr int kMoments = 10;  // 1, wx, wy, wz, wxx, wxy, wxz, wyy, wyz, wzz
  static constexpr std::size_t kMaxRays = 2'000'000;

  BeamDeposition(const Scene& scene, const mesh::StructuredGrid& grid, const MaterialFields& m,
                 std::vector<CollimatedBeam> beams, double tolerance);

  /// Traces until the quadrature estimate meets the tolerance (every process of a
  /// distributed run traces all the rays: the same values everywhere).
  void compute(int threads);

  /// Cell averages [bin][cell][kMoments].
  const std::vector<double>& moments() const { return moments_; }
  /// Power leaving through each face, [face][bin].
  const std::array<std::vector<double>, 6>& outflow() const { return outflow_; }
  std::vector<double>& moments() { return moments_; }
  std::array<std::vector<double>, 6>& outflow() { return outflow_; }
  /// Power the beams bring in through `face` in bin `bin`: F times the lit area.
  double inflow(int face, std::size_t bin) const;

  std::size_t rays() const { return rays_; }
  int samples() const { return samples_; }           // k of the last deposition
  double estimated_error() const { return error_; }  // relative to the largest G; NaN: none
  double tolerance() const { return tolerance_; }

 private:
  struct Deposit {
    std::vector<double> moments;
    std::array<std::vector<double>, 6> outflow;
    std::size_t rays = 0;
  };
  Deposit deposit(int k, int threads) const;
  std::size_t ray_count(int k) const;  // with k patches per resolved axis of each face cell

  const Scene& scene_;
  Scene index_scene_;  // the scene whose index the rays follow: none where refraction is off
  const mesh::StructuredGrid& grid_;
  const MaterialFields& materials_;
  std::vector<CollimatedBeam> beams_;
  double tolerance_;
  std::vector<double> sigma_t_;  // [bin][cell]
  std::vector<double> moments_;
  std::array<std::vector<double>, 6> outflow_;
  std::size_t rays_ = 0;
  int samples_ = 0;
  double error_ = 0.0;
};

}  // namespace ordinate::rays
