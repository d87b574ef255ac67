#include "quadrature/product_quadrature.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "quadrature/gauss_legendre.hpp"

namespace ordinate::quadrature {

ProductQuadrature::ProductQuadrature(int n_mu, int n_phi, PolarAxis polar_axis)
    : n_mu_(n_mu), n_phi_(n_phi), polar_axis_(polar_axis) {
  if (n_mu < 2 || n_mu % 2 != 0) throw std::invalid_argument("n_mu must be even and >= 2");
  if (n_phi < 2 || n_phi % 2 != 0) throw std::invalid_argument("n_phi must be even and >= 2");
  const GaussLegendre gl = gauss_legendre(n_mu);
  const double dphi = 2.0 * std::numbers::pi / n_phi;
  double mu_lo = -1.0;
  for (int a = 0; a < n_mu; ++a) {
    // The Gauss weights are the widths of the mu cells; the node lies inside its cell.
    const double mu_hi = (a == n_mu - 1) ? 1.0 : mu_lo + gl.weights[a];
    const double mu = gl.nodes[a];
    const double sin_theta = std::sqrt(std::max(0.0, 1.0 - mu * mu));
    for (int b = 0; b < n_phi; ++b) {
      const double phi = (b + 0.5) * dphi;
      const double c = sin_theta * std::cos(phi), s = sin_theta * std::sin(phi);
      const glm::dvec3 omega =
          polar_axis == PolarAxis::z ? glm::dvec3(c, s, mu) : glm::dvec3(mu, c, s);
      ordinates_.push_back(
          {mu, phi, mu_lo, mu_hi, b * dphi, (b + 1) * dphi, omega, gl.weights[a] * dphi});
    }
    mu_lo = mu_hi;
  }
  // Reflection partners by construction, O(N): negating the polar component maps mu cell
  // a to n_mu - 1 - a (Gauss nodes are symmetric); negating sin(theta) cos(phi) maps phi
  // to pi - phi, cell b to n_phi / 2 - 1 - b; negating sin(theta) sin(phi) maps phi to
  // -phi, cell b to n_phi - 1 - b. Each partner is checked against the negated direction.
  auto index = [n_phi](int a, int b) {
    return static_cast<std::size_t>(a * n_phi + ((b % n_phi) + n_phi) % n_phi);
  };
  for (int axis = 0; axis < 3; ++axis) {
    // Which component of the polar frame (mu, cos part, sin part) this Cartesian axis is.
    const int component =
        polar_axis == PolarAxis::z ? (axis == 2 ? 0 : axis + 1) : (axis == 0 ? 0 : axis);
    reflection_[axis].resize(size());
    for (int a = 0; a < n_mu; ++a)
      for (int b = 0; b < n_phi; ++b) {
        const std::size_t d = index(a, b);
        const std::size_t e = component == 0   ? index(n_mu - 1 - a, b)
                              : component == 1 ? index(a, n_phi / 2 - 1 - b)
                                               : index(a, n_phi - 1 - b);
        glm::dvec3 target = ordinates_[d].omega;
        target[axis] = -target[axis];
        const glm::dvec3 diff = ordinates_[e].omega - target;
        if (std::abs(diff.x) + std::abs(diff.y) + std::abs(diff.z) > 1e-12)
          throw std::logic_error("quadrature lacks a reflection partner on axis " +
                                 std::to_string(axis));
        reflection_[axis][d] = e;
      }
  }
}

}  // namespace ordinate::quadrature
