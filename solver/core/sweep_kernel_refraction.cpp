// The sweep through a graded index: the discrete relation of sweep_kernel.hpp with face
// values reconstructed in L / eta^2 and the angular outflow as an extra removal,
//   sum_a |w_a|/h_a (eta2_out,a Lt_out,a - L_in,a) + (sigma_t + r_ang) L = q,
// closed by Lt_out = L / eta2_c (step) or Lt_out = 2 L / eta2_c - L_in / eta2_in (diamond).
#include <cmath>
#include <cstdint>

#include "solver/core/sweep_kernel.hpp"

namespace ordinate::sweep {

namespace {

template <int Dim, SpatialScheme Scheme, bool Repair>
SweepCounters refractive_impl(const Block& b, const OrdinateSweep& o) {
  SweepCounters counters;
  const RefractiveCells& r = *o.refraction;
  const double a[3] = {o.coefficient[0], Dim >= 2 ? o.coefficient[1] : 0.0, Dim >= 3 ? o.coefficient[2] : 0.0};
  const auto nx = static_cast<std::ptrdiff_t>(b.nx), ny = static_cast<std::ptrdiff_t>(b.ny),
             nz = static_cast<std::ptrdiff_t>(b.nz);
  const bool px = o.positive[0], py = Dim < 2 || o.positive[1], pz = Dim < 3 || o.positive[2];
  const std::ptrdiff_t i0 = px ? 0 : nx - 1, di = px ? 1 : -1;
  const std::ptrdiff_t j0 = py ? 0 : ny - 1, dj = py ? 1 : -1;
  const std::ptrdiff_t k0 = pz ? 0 : nz - 1, dk = pz ? 1 : -1;
  const int S = o.source_terms, K = o.moment_terms;
  for (std::ptrdiff_t kk = 0; kk < nz; ++kk) {
    const std::ptrdiff_t k = k0 + kk * dk;
    for (std::ptrdiff_t jj = 0; jj < ny; ++jj) {
      const std::ptrdiff_t j = j0 + jj * dj;
      double in_x = o.x_face[k * ny + j];
      double* y_row = o.y_face + k * nx;
      double* z_row = o.z_face + j * nx;
      for (std::ptrdiff_t ii = 0; ii < nx; ++ii) {
        const std::ptrdiff_t i = i0 + ii * di;
        const std::ptrdiff_t c = (k * ny + j) * nx + i;
        double q = 0.0;
        for (int s = 0; s < S; ++s) q += o.source[c * S + s] * o.source_basis[s];
        q += o.angular_source[c];
        const double e2 = r.eta2_cell[c];
        // eta^2 on the inflow and outflow face of each axis.
        const std::ptrdiff_t fx = (k * ny + j) * (nx + 1) + i, fy = (k * (ny + 1) + j) * nx + i,
                             fz = (k * ny + j) * nx + i;
        const double e_in[3] = {r.eta2_face[0][fx + (px ? 0 : 1)], Dim >= 2 ? r.eta2_face[1][fy + (py ? 0 : nx)] : 1.0,
                                Dim >= 3 ? r.eta2_face[2][fz + (pz ? 0 : nx * ny)] : 1.0};
        const double e_out[3] = {r.eta2_face[0][fx + (px ? 1 : 0)], Dim >= 2 ? r.eta2_face[1][fy + (py ? nx : 0)] : 1.0,
                                 Dim >= 3 ? r.eta2_face[2][fz + (pz ? nx * ny : 0)] : 1.0};
        const double in[3] = {in_x, Dim >= 2 ? y_row[i] : 0.0, Dim >= 3 ? z_row[i] : 0.0};
        double out[3] = {0.0, 0.0, 0.0};
        double psi;
        const double removal = o.sigma_t[c] + r.angular_removal[c];
        if constexpr (Scheme == SpatialScheme::step) {
          double num = q, den = removal;
          for (int d = 0; d < Dim; ++d) {
            num += a[d] * in[d];
            den += a[d] * e_out[d] / e2;
          }
          psi = num / den;
          for (int d = 0; d < Dim; ++d) out[d] = e_out[d] * psi / e2;
        } else {
          bool zeroed[3] = {false, false, false};
          for (int pass = 0; pass <= Dim; ++pass) {
            double num = q, den = removal;
            for (int d = 0; d < Dim; ++d) {
              if (zeroed[d]) {
                num += a[d] * in[d];
              } else {
                num += a[d] * (in[d] + e_out[d] * in[d] / e_in[d]);
                den += 2.0 * a[d] * e_out[d] / e2;
              }
            }
            psi = num / den;
            bool changed = false;
            for (int d = 0; d < Dim; ++d) {
              out[d] = zeroed[d] ? 0.0 : e_out[d] * (2.0 * psi / e2 - in[d] / e_in[d]);
              if (Repair && out[d] < 0.0) zeroed[d] = changed = true, out[d] = 0.0;
            }
            if (!changed) break;
            ++counters.negative_fixups;
          }
        }
        in_x = out[0];
        if constexpr (Dim >= 2) y_row[i] = out[1];
        if constexpr (Dim >= 3) z_row[i] = out[2];
        if (o.angular_flux) o.angular_flux[c] = psi;
        double* m = o.moments + c * K;
        for (int t = 0; t < K; ++t) m[t] += o.moment_basis[t] * psi;
      }
      o.x_face[k * ny + j] = in_x;
    }
  }
  return counters;
}

template <int Dim>
SweepCounters refractive_scheme(const Block& b, const OrdinateSweep& o, SpatialScheme scheme, Fixup fixup) {
  if (scheme == SpatialScheme::step) return refractive_impl<Dim, SpatialScheme::step, false>(b, o);
  return fixup == Fixup::on ? refractive_impl<Dim, SpatialScheme::diamond, true>(b, o)
                            : refractive_impl<Dim, SpatialScheme::diamond, false>(b, o);
}

}  // namespace

SweepCounters sweep_block_refractive(const Block& block, const OrdinateSweep& sweep, int dimension,
                                     SpatialScheme scheme, Fixup fixup) {
  switch (dimension) {
    case 1: return refractive_scheme<1>(block, sweep, scheme, fixup);
    case 2: return refractive_scheme<2>(block, sweep, scheme, fixup);
    default: return refractive_scheme<3>(block, sweep, scheme, fixup);
  }
}

}  // namespace ordinate::sweep
