#pragma once
// Product quadrature on the unit sphere: Gauss–Legendre cells in mu times uniform cells
// in phi. Each ordinate is a cell of the sphere whose weight is its solid angle.

#include <array>
#include <cstddef>
#include <glm/vec3.hpp>
#include <vector>

namespace ordinate::quadrature {

/// Which Cartesian axis the polar angle is measured from. "z" is the convention of
/// PHYSICS.md; "x" makes mu the slab cosine of a 1D problem along x, so that the
/// product rule is a Gauss–Legendre S_N in that cosine.
enum class PolarAxis { x, z };

/// One discrete direction: the cell [mu_lo, mu_hi] x [phi_lo, phi_hi] of the sphere,
/// represented by its unit vector at (mu, phi); weight = (mu_hi - mu_lo)(phi_hi - phi_lo).
struct Ordinate {
  double mu, phi;
  double mu_lo, mu_hi, phi_lo, phi_hi;
  glm::dvec3 omega;
  double weight;
};

/// The direction set. Ordinates are stored mu-major (index = mu_cell * n_phi + phi_cell).
/// Reflection partners are precomputed per axis: reflected(axis, d) has omega[axis]
/// negated and every other component equal, which needs n_phi even.
class ProductQuadrature {
 public:
  ProductQuadrature(int n_mu, int n_phi, PolarAxis polar_axis = PolarAxis::z);

  std::size_t size() const { return ordinates_.size(); }
  const Ordinate& operator[](std::size_t d) const { return ordinates_[d]; }
  const std::vector<Ordinate>& ordinates() const { return ordinates_; }
  int n_mu() const { return n_mu_; }
  int n_phi() const { return n_phi_; }
  PolarAxis polar_axis() const { return polar_axis_; }
  std::size_t reflected(int axis, std::size_t d) const { return reflection_[axis][d]; }

 private:
  int n_mu_, n_phi_;
  PolarAxis polar_axis_;
  std::vector<Ordinate> ordinates_;
  std::array<std::vector<std::size_t>, 3> reflection_;
};

}  // namespace ordinate::quadrature
