#pragma once
// Final gather at a point: the moments of the radiance arriving there, from backward
// curved rays over the whole sphere of directions (solver/rays/ray_radiance.hpp), each
// integrating the solved scene's source along its path:
//   G(x) = integral over 4 pi of L(x, omega) d omega,  likewise F and P,
// with q~ = (emission + sigma_s G / 4 pi) / eta^2 from the solved G per cell, or, where
// the first-collision method traced the uncollided part (which the caller adds at the
// point itself), sigma_s G / 4 pi alone: the collided light, whose ray effects the
// ordinates' discrete directions put into the cells' G but whose integral along the
// rays to the point smooths them out (a last-collision estimate).
//
// The sphere is split into kBands bands of equal mu (equal solid angle) times 2 kBands
// azimuths; each patch's integral is estimated from its centre ray and from the rays at
// the centres of its four quarters, and a patch whose two estimates differ by more than
// its share of the tolerance (tolerance x |G| x its solid angle / 4 pi, with |G| from the
// first pass) is split into those quarters, down to kMaxDepth levels.

#include <cstddef>
#include <glm/vec3.hpp>
#include <vector>

#include "solver/rays/ray_radiance.hpp"

namespace ordinate::rays {

class FinalGather {
 public:
  static constexpr int kMoments = 10;  // 1, wx, wy, wz, wxx, wxy, wxz, wyy, wyz, wzz
  static constexpr int kBands = 8, kMaxDepth = 4;

  /// `bin_G` [bin][cell]: the solved G; `uncollided_traced`: the first-collision method
  /// traced the emission (and the isotropic walls when `walls_traced`), which the gather
  /// then leaves out.
  FinalGather(const Scene& scene, const mesh::StructuredGrid& grid, const MaterialFields& m,
              const FrequencyBins& bins, const BoundaryConditions& boundaries,
              const std::vector<double>& bin_G, bool uncollided_traced, bool walls_traced,
              double tolerance);

  struct Gathered {
    std::vector<double> moments;  // [bin][kMoments] raw moments of the arriving radiance
    std::size_t rays = 0;
    bool converged = true;  // every patch met its share of the tolerance within kMaxDepth
  };
  Gathered at(const glm::dvec3& x, int threads) const;

 private:
  RayRadiance radiance_;
  double tolerance_;
};

}  // namespace ordinate::rays
