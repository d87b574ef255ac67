#pragma once
#include <vector>

namespace ordinate::quadrature {

/// Real orthonormal spherical harmonics Y_lm(mu, phi) for l <= order, in the order
/// (l, m) = (0,0), (1,-1), (1,0), (1,1), (2,-2), ...: index l*l + l + m.
/// With them the addition theorem P_l(w.w') = 4 pi/(2l+1) sum_m Y_lm(w) Y_lm(w') turns a
/// Legendre-expanded phase function into a sum over angular moments.
std::vector<double> real_spherical_harmonics(int order, double mu, double phi);

inline int harmonic_count(int order) { return (order + 1) * (order + 1); }
inline int harmonic_degree(int index) {
  int l = 0;
  while ((l + 1) * (l + 1) <= index) ++l;
  return l;
}

}  // namespace ordinate::quadrature
