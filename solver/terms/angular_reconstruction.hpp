#pragma once
// Second order in angle for the refraction fluxes: the value a direction face carries,
// reconstructed inside its upwind direction cell instead of taken as the cell's average.
//
// Refraction's face integrals F (the exact flux of (g - w (w . g)) . n, g = grad ln eta)
// stay as they are; only the value they carry changes, from L_up to
//   L_face = L_up + theta (L_across - L_up),                      0 <= theta <= 1,
//   theta  = min(1, (dx / h) 2 r / (1 + r)) for r > 0, else 0,
//   r      = (h / h_far) (L_up - L_far) / (L_across - L_up),
// per coordinate of the product (mu, phi) mesh: phi for phi faces, the latitude
// xi = asin(mu) for mu faces. h is the distance from the upwind ordinate's node to the
// node across the face, h_far to the node on its far side, dx to the face. This is van
// Leer's limited slope (the harmonic mean of the two one-sided slopes) in flux-limiter
// form on non-uniform cells, and it is chosen because:
//  - it is second order where L is smooth and needs no parameter;
//  - a uniform L gives r's numerator and denominator zero and theta (L_across - L_up) = 0
//    exactly, so L = eta^2 B stays an exact discrete solution (well balance), and the
//    fluxes are still differences of the same face values (conservation to round-off);
//  - the face value never leaves the range of L_up and L_across: non-negative cells give
//    non-negative faces (positivity; the cap theta <= 1 holds it on the Gauss-Legendre
//    cells, whose nodes are not centred), and a face at a local extremum carries L_up;
//  - at an extremum in angle (r <= 0) it falls back to the upwind value, which is where
//    the curvilinear S_N literature's diamond-in-angle closures dip negative (weighted
//    diamond with alpha coefficients that preserve a constant, Lewis & Miller ch. 4;
//    Morel & Montry 1984): those are second order too but need a set-to-zero fixup.
// Latitude rather than mu: a function smooth on the sphere has dL/dmu ~ 1/sqrt(1 - mu^2)
// at the poles, its latitude derivative stays bounded. At a polar cap the far neighbour
// is the cap cell at the opposite azimuth, across the pole, on the great circle through
// both (latitude distance 2 (pi/2 - |xi|)). The cell around -grad eta, whose faces are
// all outflow, is reconstructed like any other: the limiter needs both neighbours'
// values, not an inflow. With n_phi = 2 the far phi neighbour is the one across the face
// and theta is 0: an azimuthally uniform slab keeps its first-order phi faces, which
// carry no flux there.
//
// How it is solved: the face value is carried as a multiple of its upwind value,
//   L_face = mu L_up,   mu = 1 + theta (L_across - L_up) / L_up  in [0, 1 + 2 dx / h_far]
// (mu = 1 where L_up = 0; the bound holds because the face value exceeds L_up by at most
// 2 (dx / h_far) (L_up - L_far)). With mu taken from the last iterate, the sweep is the
// first-order one with every face's rate F scaled by mu: the same upwind order in each
// cell, every coefficient non-negative, so every iterate stays non-negative, and the
// fixed point is the second-order solution. (A lagged increment F theta (L_across - L_up)
// as a source instead can turn an ordinate's source negative, and converged more slowly:
// docs/refraction.md.) mu depends on psi, so the sweep is nonlinear and the solve mixes
// sweeps (core/anderson.cpp) instead of handing a linear operator to GMRES.

#include <array>
#include <cstddef>
#include <vector>

#include "quadrature/product_quadrature.hpp"

namespace ordinate {

class AngularReconstruction {
 public:
  /// A direction face of Refraction: flux k . g (quadrature frame) from `from` to `to`.
  struct FaceFlux {
    std::size_t from, to;
    std::array<double, 3> k;
  };
  AngularReconstruction(const quadrature::ProductQuadrature& quadrature,
                        const std::vector<FaceFlux>& faces);

  /// Where mu of a face goes, per orientation: cell c's value at base[c * stride] (the
  /// upwind ordinate's slot in the sweep's layout). [face] forward (from upwind), backward.
  struct RatioTargets {
    std::vector<double*> forward, backward;
    std::vector<std::size_t> forward_stride, backward_stride;
  };
  /// mu of every face and cell from psi [ordinate][cell] of one bin (gradient [cell][3],
  /// grad ln eta in the quadrature's frame), written where `targets` say, for the
  /// orientation the flux k . g has in that cell (the other orientation's slot is left
  /// as it is: its rate is zero there).
  void ratios(const double* psi, const double* gradient, std::size_t cells,
              const RatioTargets& targets, int threads) const;

 private:
  /// One face seen with one of its ends upwind: the ordinates up, across and far, the
  /// distance ratios 2 dx / h and h / h_far, and mu's bound 1 + 2 dx / h_far.
  struct Upwind {
    std::size_t up, across, far;
    double two_dx_over_h, h_over_far, largest;
  };
  struct Face {
    std::array<double, 3> k;
    Upwind forward, backward;  // from upwind (k . g > 0), to upwind
  };
  void ratios_of_cells(const double* psi, const double* gradient, std::size_t cells,
                       std::size_t first, std::size_t count, const RatioTargets& targets) const;

  std::size_t ordinates_ = 0;
  std::vector<Face> faces_;
};

}  // namespace ordinate
