// The sweep of a batch through a graded index (sweep_kernel.hpp, RefractiveBatch): face
// values reconstructed in L / eta^2, the angular outflow as an extra removal, and the
// angular inflow between the batch's lanes solved within each cell in upwind order.
#include <cmath>
#include <cstdint>

#include "solver/core/sweep_kernel.hpp"

namespace ordinate::sweep {

namespace {

/// Sorts `order` by increasing key; the previous cell's order is nearly sorted for the
/// next cell (the gradient varies smoothly), so insertion sort costs about one pass.
void sort_by_key(int* order, const double* key, int n) {
  for (int i = 1; i < n; ++i) {
    const int lane = order[i];
    const double k = key[lane];
    int j = i - 1;
    while (j >= 0 && key[order[j]] > k) {
      order[j + 1] = order[j];
      --j;
    }
    order[j + 1] = lane;
  }
}

template <int Dim, SpatialScheme Scheme, bool Repair>
SweepCounters refractive_impl(const Block& b, const RefractiveBatch& o) {
  SweepCounters counters;
  const int L = o.lanes, stride = o.stride, S = o.source_terms, K = o.moment_terms;
  const auto nx = static_cast<std::ptrdiff_t>(b.nx), ny = static_cast<std::ptrdiff_t>(b.ny),
             nz = static_cast<std::ptrdiff_t>(b.nz);
  const bool px = o.positive[0], py = Dim < 2 || o.positive[1], pz = Dim < 3 || o.positive[2];
  const std::ptrdiff_t i0 = px ? 0 : nx - 1, di = px ? 1 : -1;
  const std::ptrdiff_t j0 = py ? 0 : ny - 1, dj = py ? 1 : -1;
  const std::ptrdiff_t k0 = pz ? 0 : nz - 1, dk = pz ? 1 : -1;
  for (int l = 0; l < L; ++l) o.order[l] = l;
  for (std::ptrdiff_t kk = 0; kk < nz; ++kk) {
    const std::ptrdiff_t k = k0 + kk * dk;
    for (std::ptrdiff_t jj = 0; jj < ny; ++jj) {
      const std::ptrdiff_t j = j0 + jj * dj;
      double* const xr = o.x_face + (k * ny + j) * stride;
      for (std::ptrdiff_t ii = 0; ii < nx; ++ii) {
        const std::ptrdiff_t i = i0 + ii * di;
        const std::ptrdiff_t c = (k * ny + j) * nx + i;
        double* const yr = o.y_face + (k * nx + i) * stride;
        double* const zr = o.z_face + (j * nx + i) * stride;
        const double e2 = o.eta2_cell[c];
        // eta^2 on the inflow and outflow face of each axis (shared by the lanes).
        const std::ptrdiff_t fx = (k * ny + j) * (nx + 1) + i, fy = (k * (ny + 1) + j) * nx + i,
                             fz = (k * ny + j) * nx + i;
        const double e_in[3] = {o.eta2_face[0][fx + (px ? 0 : 1)], Dim >= 2 ? o.eta2_face[1][fy + (py ? 0 : nx)] : 1.0,
                                Dim >= 3 ? o.eta2_face[2][fz + (pz ? 0 : nx * ny)] : 1.0};
        const double e_out[3] = {o.eta2_face[0][fx + (px ? 1 : 0)],
                                 Dim >= 2 ? o.eta2_face[1][fy + (py ? nx : 0)] : 1.0,
                                 Dim >= 3 ? o.eta2_face[2][fz + (pz ? nx * ny : 0)] : 1.0};
        const double* g = o.gradient + 3 * c;
        for (int l = 0; l < L; ++l) {
          const double* w = o.direction + 3 * l;
          o.key[l] = w[0] * g[0] + w[1] * g[1] + w[2] * g[2];
        }
        sort_by_key(o.order, o.key, L);
        double* m = o.moments + c * K;
        for (int n = 0; n < L; ++n) {
          const int l = o.order[n];
          double q = o.inflow[l][c];
          for (int s = 0; s < S; ++s) q += o.source[c * S + s] * o.source_basis[s * stride + l];
          for (int e = o.coupling_begin[l]; e < o.coupling_begin[l + 1]; ++e) {
            const LaneCoupling& f = o.coupling[e];
            const double toward = f.toward * (f.k[0] * g[0] + f.k[1] * g[1] + f.k[2] * g[2]);
            if (toward > 0.0) q += toward * f.inv_weight * o.psi[f.from][c];
          }
          const double a[3] = {o.coefficient[0][l], Dim >= 2 ? o.coefficient[1][l] : 0.0,
                               Dim >= 3 ? o.coefficient[2][l] : 0.0};
          const double in[3] = {xr[l], Dim >= 2 ? yr[l] : 0.0, Dim >= 3 ? zr[l] : 0.0};
          double out[3] = {0.0, 0.0, 0.0};
          double psi;
          const double removal = o.sigma_t_of[l][c] + o.removal[l][c];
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
          xr[l] = out[0];
          if constexpr (Dim >= 2) yr[l] = out[1];
          if constexpr (Dim >= 3) zr[l] = out[2];
          o.psi[l][c] = psi;
          for (int t = 0; t < K; ++t) m[t] += o.moment_basis[t * stride + l] * psi;
        }
      }
    }
  }
  return counters;
}

template <int Dim>
SweepCounters refractive_scheme(const Block& b, const RefractiveBatch& o, SpatialScheme scheme, Fixup fixup) {
  if (scheme == SpatialScheme::step) return refractive_impl<Dim, SpatialScheme::step, false>(b, o);
  return fixup == Fixup::on ? refractive_impl<Dim, SpatialScheme::diamond, true>(b, o)
                            : refractive_impl<Dim, SpatialScheme::diamond, false>(b, o);
}

}  // namespace

SweepCounters sweep_batch_refractive(const Block& block, const RefractiveBatch& batch, int dimension,
                                     SpatialScheme scheme, Fixup fixup) {
  switch (dimension) {
    case 1: return refractive_scheme<1>(block, batch, scheme, fixup);
    case 2: return refractive_scheme<2>(block, batch, scheme, fixup);
    default: return refractive_scheme<3>(block, batch, scheme, fixup);
  }
}

}  // namespace ordinate::sweep
