#include "solver/core/sweep_kernel.hpp"

#include <cmath>
#include <cstdint>

namespace ordinate::sweep {
namespace {

/// Diamond outflow repair: faces whose outflow would be negative get zero outflow and
/// the cell value is recomputed from the balance; repeats until no face is negative.
template <int Dim>
inline double diamond_fixup(double q, double sigma_t, const double (&a)[3], const double (&in)[3], double (&out)[3],
                            std::size_t& fixups) {
  bool zeroed[3] = {false, false, false};
  double psi = 0.0;
  for (int pass = 0; pass < Dim + 1; ++pass) {
    double num = q, den = sigma_t;
    for (int d = 0; d < Dim; ++d) {
      if (zeroed[d]) {
        num += a[d] * in[d];
      } else {
        num += 2.0 * a[d] * in[d];
        den += 2.0 * a[d];
      }
    }
    psi = den > 0.0 ? num / den : 0.0;
    bool changed = false;
    for (int d = 0; d < Dim; ++d) {
      out[d] = zeroed[d] ? 0.0 : 2.0 * psi - in[d];
      if (out[d] < 0.0) {
        zeroed[d] = true;
        out[d] = 0.0;
        changed = true;
      }
    }
    if (!changed) break;
  }
  ++fixups;
  return psi;
}

template <int Dim, SpatialScheme Scheme, bool Repair, int S, int K, bool Angular, bool Store>
SweepCounters sweep_impl(const Block& b, const OrdinateSweep& o) {
  SweepCounters counters;
  const int s_terms = S > 0 ? S : o.source_terms;
  const int k_terms = K > 0 ? K : o.moment_terms;
  constexpr double kClosure = Scheme == SpatialScheme::diamond ? 2.0 : 1.0;
  const double a[3] = {std::abs(o.omega.x) / b.dx, Dim >= 2 ? std::abs(o.omega.y) / b.dy : 0.0,
                       Dim >= 3 ? std::abs(o.omega.z) / b.dz : 0.0};
  const double cx = kClosure * a[0], cy = kClosure * a[1], cz = kClosure * a[2];
  const double leak = cx + cy + cz;
  const auto nx = static_cast<std::ptrdiff_t>(b.nx), ny = static_cast<std::ptrdiff_t>(b.ny),
             nz = static_cast<std::ptrdiff_t>(b.nz);
  const std::ptrdiff_t i0 = o.omega.x > 0 ? 0 : nx - 1, di = o.omega.x > 0 ? 1 : -1;
  const std::ptrdiff_t j0 = (Dim < 2 || o.omega.y > 0) ? 0 : ny - 1, dj = (Dim < 2 || o.omega.y > 0) ? 1 : -1;
  const std::ptrdiff_t k0 = (Dim < 3 || o.omega.z > 0) ? 0 : nz - 1, dk = (Dim < 3 || o.omega.z > 0) ? 1 : -1;
  double basis0 = o.source_basis[0];
  double mb[K > 0 ? K : 1];
  if constexpr (K > 0)
    for (int k = 0; k < K; ++k) mb[k] = o.moment_basis[k];

  for (std::ptrdiff_t kk = 0; kk < nz; ++kk) {
    const std::ptrdiff_t k = k0 + kk * dk;
    for (std::ptrdiff_t jj = 0; jj < ny; ++jj) {
      const std::ptrdiff_t j = j0 + jj * dj;
      double psi_x = o.x_face[k * ny + j];
      double* y_row = o.y_face + k * nx;
      double* z_row = o.z_face + j * nx;
      const std::ptrdiff_t row = (k * ny + j) * nx;
      for (std::ptrdiff_t ii = 0; ii < nx; ++ii) {
        const std::ptrdiff_t i = i0 + ii * di;
        const std::ptrdiff_t c = row + i;
        double q;
        if constexpr (S == 1) {
          q = o.source[c] * basis0;
        } else {
          q = 0.0;
          const double* src = o.source + c * s_terms;
          for (int s = 0; s < s_terms; ++s) q += src[s] * o.source_basis[s];
        }
        if constexpr (Angular) q += o.angular_source[c];
        const double in_y = Dim >= 2 ? y_row[i] : 0.0;
        const double in_z = Dim >= 3 ? z_row[i] : 0.0;
        // The reciprocal does not depend on the upwind value, so computing it apart keeps
        // the division off the cell-to-cell dependency chain along x.
        const double inverse = 1.0 / (o.sigma_t[c] + leak);
        double psi = (q + cy * in_y + cz * in_z + cx * psi_x) * inverse;
        if constexpr (Scheme == SpatialScheme::step) {
          psi_x = psi;
          if constexpr (Dim >= 2) y_row[i] = psi;
          if constexpr (Dim >= 3) z_row[i] = psi;
        } else {
          double out[3] = {2.0 * psi - psi_x, Dim >= 2 ? 2.0 * psi - in_y : 0.0, Dim >= 3 ? 2.0 * psi - in_z : 0.0};
          if (Repair && (out[0] < 0.0 || out[1] < 0.0 || out[2] < 0.0)) {
            const double in[3] = {psi_x, in_y, in_z};
            psi = diamond_fixup<Dim>(q, o.sigma_t[c], a, in, out, counters.negative_fixups);
          }
          psi_x = out[0];
          if constexpr (Dim >= 2) y_row[i] = out[1];
          if constexpr (Dim >= 3) z_row[i] = out[2];
        }
        if constexpr (Store) o.angular_flux[c] = psi;
        double* m = o.moments + c * k_terms;
        if constexpr (K > 0) {
          for (int t = 0; t < K; ++t) m[t] += mb[t] * psi;
        } else {
          for (int t = 0; t < k_terms; ++t) m[t] += o.moment_basis[t] * psi;
        }
      }
      o.x_face[k * ny + j] = psi_x;
    }
  }
  return counters;
}

template <int Dim, SpatialScheme Scheme, bool Repair, bool Angular>
SweepCounters dispatch_terms(const Block& b, const OrdinateSweep& o) {
  // psi is stored by the output sweep of transient steps and by every sweep whose
  // angular flux feeds a coupling (frequency shift).
  if (o.angular_flux) {
    if (o.source_terms == 1 && o.moment_terms == 1) return sweep_impl<Dim, Scheme, Repair, 1, 1, Angular, true>(b, o);
    if (o.source_terms == 1 && o.moment_terms == 10) return sweep_impl<Dim, Scheme, Repair, 1, 10, Angular, true>(b, o);
    return sweep_impl<Dim, Scheme, Repair, 0, 0, Angular, true>(b, o);
  }
  if (o.source_terms == 1 && o.moment_terms == 1) return sweep_impl<Dim, Scheme, Repair, 1, 1, Angular, false>(b, o);
  if (o.source_terms == 1 && o.moment_terms == 10) return sweep_impl<Dim, Scheme, Repair, 1, 10, Angular, false>(b, o);
  return sweep_impl<Dim, Scheme, Repair, 0, 0, Angular, false>(b, o);
}

template <int Dim, SpatialScheme Scheme, bool Repair>
SweepCounters dispatch_angular(const Block& b, const OrdinateSweep& o) {
  return o.angular_source ? dispatch_terms<Dim, Scheme, Repair, true>(b, o) : dispatch_terms<Dim, Scheme, Repair, false>(b, o);
}

template <int Dim>
SweepCounters dispatch_scheme(const Block& b, const OrdinateSweep& o, SpatialScheme scheme, Fixup fixup) {
  if (scheme == SpatialScheme::step) return dispatch_angular<Dim, SpatialScheme::step, false>(b, o);
  return fixup == Fixup::on ? dispatch_angular<Dim, SpatialScheme::diamond, true>(b, o)
                            : dispatch_angular<Dim, SpatialScheme::diamond, false>(b, o);
}

}  // namespace

SweepCounters sweep_block(const Block& block, const OrdinateSweep& sweep, int dimension, SpatialScheme scheme,
                          Fixup fixup) {
  if (sweep.refraction) return sweep_block_refractive(block, sweep, dimension, scheme, fixup);
  switch (dimension) {
    case 1: return dispatch_scheme<1>(block, sweep, scheme, fixup);
    case 2: return dispatch_scheme<2>(block, sweep, scheme, fixup);
    default: return dispatch_scheme<3>(block, sweep, scheme, fixup);
  }
}

}  // namespace ordinate::sweep
