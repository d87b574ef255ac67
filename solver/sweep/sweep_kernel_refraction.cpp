// The sweep of a batch through a graded index (sweep_kernel.hpp, RefractiveBatch): face
// values reconstructed in L / eta^2, the angular outflow as an extra removal, and the
// angular inflow between the batch's lanes solved within each cell in upwind order.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "solver/sweep/lane_sums.hpp"
#include "solver/sweep/sweep_kernel.hpp"

namespace ordinate::sweep {

namespace {

/// Sorts `order` by increasing key; a neighbouring cell's order is nearly sorted for
/// this one (the gradient varies smoothly), so insertion sort moves few lanes far.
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

/// The row's previous psi into the row buffer, lane-innermost ([i][lane]): read and
/// written per lane in runs of nx values, not a few values a cell from rows nx ny nz
/// doubles apart (multiples of 4 KiB on the usual grids, which fall in one L1 set and
/// evict each other). The row's cells keep their psi there until their group of
/// kHarmonicGroup cells has its moments summed together; the padding lanes are zero, so
/// that sums by lane may run over whole registers.
inline void gather_row_psi(const RefractiveBatch& o, std::ptrdiff_t row, std::ptrdiff_t nx,
                           std::ptrdiff_t row_stride) {
  const int L = o.lanes, stride = o.stride;
  for (int l = 0; l < L; ++l) {
    const double* from = o.psi[l] + row;
    for (std::ptrdiff_t i = 0; i < nx; ++i) o.row_psi[i * row_stride + l] = from[i];
  }
  if (L < stride)
    for (std::ptrdiff_t i = 0; i < nx; ++i)
      std::fill(o.row_psi + i * row_stride + L, o.row_psi + i * row_stride + stride, 0.0);
}

/// The row buffer's psi back to each lane's row of cells.
inline void scatter_row_psi(const RefractiveBatch& o, std::ptrdiff_t row, std::ptrdiff_t nx,
                            std::ptrdiff_t row_stride) {
  for (int l = 0; l < o.lanes; ++l) {
    double* to = o.psi[l] + row;
    for (std::ptrdiff_t i = 0; i < nx; ++i) to[i] = o.row_psi[i * row_stride + l];
  }
}

/// The diamond fixup of one cell (rare): its lanes solved again in upwind order from the
/// previous sweep's values, each lane whose outflow would be negative with those faces
/// zeroed and the cell rebalanced, since a repaired lane changes the inflow of the lanes
/// after it. Sets the repaired lanes' outflow faces and o.repaired.
template <int Dim, class InflowOf>
[[gnu::noinline]] void repair_cell(const RefractiveBatch& o, int L, const std::uint16_t* order,
                                   double* cell_psi, const double* psi_of_cell, double* xr,
                                   double* yr, double* zr, const double (&r_out)[3],
                                   const double (&r_io)[3], const double (&e_in)[3],
                                   const double (&e_out)[3], double e2, const InflowOf& inflow_of,
                                   SweepCounters& counters) {
  for (int l = 0; l < L; ++l) cell_psi[l] = psi_of_cell[l];
  for (int n = 0; n < L; ++n) {
    const int l = order[n];
    const double angular = inflow_of(l);
    double psi = (o.numerator[l] + angular) * o.denominator[l];
    o.repaired[l] = 0;
    const double in[3] = {xr[l], Dim >= 2 ? yr[l] : 0.0, Dim >= 3 ? zr[l] : 0.0};
    bool negative = false;
    for (int d = 0; d < Dim; ++d)
      negative = negative || 2.0 * r_out[d] * psi - r_io[d] * in[d] < 0.0;
    if (negative) {
      // Zero the negative outflows and rebalance, until none is negative.
      const double a[3] = {o.coefficient[0][l], Dim >= 2 ? o.coefficient[1][l] : 0.0,
                           Dim >= 3 ? o.coefficient[2][l] : 0.0};
      const double q = o.source_of[l] + angular, removal = o.removal_of[l];
      bool zeroed[3] = {false, false, false};
      double out[3] = {0.0, 0.0, 0.0};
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
        if (!(den > 0.0)) {
          // Every outflow zeroed in a cell that removes nothing (a void): 0 / 0
          // (the inflow of a non-physical iterate, e.g. after GMRES, is
          // negative). The step closure still balances the cell; take it.
          num = q, den = removal;
          for (int d = 0; d < Dim; ++d) num += a[d] * in[d], den += a[d] * r_out[d];
          psi = num / den;
          for (int d = 0; d < Dim; ++d) out[d] = r_out[d] * psi;
          break;
        }
        psi = num / den;
        bool changed = false;
        for (int d = 0; d < Dim; ++d) {
          out[d] = zeroed[d] ? 0.0 : e_out[d] * (2.0 * psi / e2 - in[d] / e_in[d]);
          if (out[d] < 0.0) zeroed[d] = changed = true, out[d] = 0.0;
        }
        if (!changed) break;
        ++counters.negative_fixups;
      }
      xr[l] = out[0];
      if constexpr (Dim >= 2) yr[l] = out[1];
      if constexpr (Dim >= 3) zr[l] = out[2];
      o.repaired[l] = 1;
    }
    cell_psi[l] = psi;
  }
}

/// Cell c's moments: by register of terms for a group of kHarmonicGroup cells along x
/// once its last cell (ii) is solved, else term by term over the lanes of this cell.
[[gnu::always_inline]] inline void add_cell_moments(const RefractiveBatch& o, std::ptrdiff_t ii,
                                                    std::ptrdiff_t nx, std::ptrdiff_t i,
                                                    std::ptrdiff_t di, std::ptrdiff_t c,
                                                    std::ptrdiff_t row_stride,
                                                    const double* psi_of_cell) {
  constexpr std::ptrdiff_t W = kLaneWidth;
  const int L = o.lanes, stride = o.stride, K = o.moment_terms;
  if (o.moment_basis_by_term) {
    // The group's moments together, once its last cell is solved.
    const int cells = static_cast<int>(ii % kHarmonicGroup) + 1;
    if (cells == kHarmonicGroup || ii + 1 == nx) {
      const double* psi[kHarmonicGroup];
      double* m[kHarmonicGroup];
      for (int n = 0; n < cells; ++n) {
        const std::ptrdiff_t back = (cells - 1 - n) * di;
        psi[n] = o.row_psi + (i - back) * row_stride;
        m[n] = o.moments + (c - back) * K;
      }
      with_cells<kHarmonicGroup>(cells, [&](auto count) {
        moments_by_term<W, decltype(count)::value>(o.moment_basis_by_term, K, L, psi, m);
      });
    }
  } else {
    double* m = o.moments + c * K;
    for (int t = 0; t < K; ++t) {
      const double* basis = o.moment_basis + t * stride;
      double part[W] = {};
      for (std::ptrdiff_t v = 0; v < stride; v += W) {
#pragma omp simd
        for (std::ptrdiff_t w = 0; w < W; ++w) part[w] += basis[v + w] * psi_of_cell[v + w];
      }
      m[t] += lane_sum<W>(part);
    }
  }
}

/// Pass 1 of a cell, all lanes at once: the source, the coupling rates (times the face
/// ratios mu at second order), the removal, and the numerator and reciprocal denominator
/// of everything but the inflow from the batch's own directions, which must wait for the
/// upwind lanes of this cell; cell_psi starts from the previous sweep's values.
template <int Dim, SpatialScheme Scheme, bool Scaled>
[[gnu::always_inline]] inline void prepare_cell(const RefractiveBatch& o, std::ptrdiff_t c,
                                                const double* g, const double* xr, const double* yr,
                                                const double* zr, const double (&r_out)[3],
                                                const double (&r_io)[3], double* cell_psi,
                                                const double* psi_of_cell) {
  const int L = o.lanes, stride = o.stride, S = o.source_terms;
  // Pass 1, all lanes at once: everything but the inflow from the batch's own
  // directions, which must wait for the upwind lanes of this cell.
  // (The moment source first, term by term, so that the lane loops vectorize.)
  const double* inflow = o.inflow + c * L;
#pragma omp simd
  for (int l = 0; l < L; ++l) o.source_of[l] = inflow[l];
  for (int s = 0; s < S; ++s) {
    const double q = o.source[c * S + s];
    const double* basis = o.source_basis + s * stride;
#pragma omp simd
    for (int l = 0; l < L; ++l) o.source_of[l] += q * basis[l];
  }
  const LaneCouplings& lc = o.coupling;
  // Second order in angle: every face's rate times its value's ratio mu to the
  // sending lane's psi, the same mu for the sender's removal and the receiver's gain.
  [[maybe_unused]] const double* mu = Scaled ? o.face_ratio + c * o.ratio_stride : nullptr;
#pragma omp simd
  for (int e = 0; e < lc.faces; ++e) {
    const double rate = std::max(lc.k[0][e] * g[0] + lc.k[1][e] * g[1] + lc.k[2][e] * g[2], 0.0);
    if constexpr (Scaled)
      o.rate[e] = rate * mu[e];  // the couplings' [slot][lane] is the ratios'
    else
      o.rate[e] = rate;
  }
#pragma omp simd
  for (int l = 0; l < L; ++l) {
    const double q = o.source_of[l];
    double outflow = 0.0;
    for (int s = 0; s < kOutflowFaces; ++s) {
      const std::ptrdiff_t at = s * L + l;
      const double rate = std::max(
          o.outflow_k[0][at] * g[0] + o.outflow_k[1][at] * g[1] + o.outflow_k[2][at] * g[2], 0.0);
      if constexpr (Scaled)
        outflow += rate * mu[at];
      else
        outflow += rate;
    }
    o.removal_of[l] = o.sigma_t_of[l][c] + outflow;
    double num = q, den = o.removal_of[l];
    const double in_x = xr[l], in_y = Dim >= 2 ? yr[l] : 0.0, in_z = Dim >= 3 ? zr[l] : 0.0;
    const double ax = o.coefficient[0][l], ay = Dim >= 2 ? o.coefficient[1][l] : 0.0,
                 az = Dim >= 3 ? o.coefficient[2][l] : 0.0;
    if constexpr (Scheme == SpatialScheme::step) {
      num += ax * in_x + ay * in_y + az * in_z;
      den += ax * r_out[0] + ay * r_out[1] + az * r_out[2];
    } else {
      num +=
          ax * in_x * (1.0 + r_io[0]) + ay * in_y * (1.0 + r_io[1]) + az * in_z * (1.0 + r_io[2]);
      den += 2.0 * (ax * r_out[0] + ay * r_out[1] + az * r_out[2]);
    }
    o.numerator[l] = num;
    o.denominator[l] = 1.0 / den;  // a reciprocal: the ordered solve below multiplies
    // The previous sweep's value, until pass 2 solves this lane in this cell.
    cell_psi[l] = psi_of_cell[l];
  }
}

/// Pass 3 of a cell, all lanes at once: psi into the row buffer and the outflow faces
/// (after a repair, only of the lanes the repair did not set).
template <int Dim, SpatialScheme Scheme>
[[gnu::always_inline]] inline void write_outflow(const RefractiveBatch& o, bool repair,
                                                 const double* cell_psi, double* psi_of_cell,
                                                 double* xr, double* yr, double* zr,
                                                 const double (&r_out)[3],
                                                 const double (&r_io)[3]) {
  const int L = o.lanes;
  if (!repair) {
#pragma omp simd
    for (int l = 0; l < L; ++l) {
      const double p = cell_psi[l];
      psi_of_cell[l] = p;
      if constexpr (Scheme == SpatialScheme::step) {
        xr[l] = r_out[0] * p;
        if constexpr (Dim >= 2) yr[l] = r_out[1] * p;
        if constexpr (Dim >= 3) zr[l] = r_out[2] * p;
      } else {
        xr[l] = 2.0 * r_out[0] * p - r_io[0] * xr[l];
        if constexpr (Dim >= 2) yr[l] = 2.0 * r_out[1] * p - r_io[1] * yr[l];
        if constexpr (Dim >= 3) zr[l] = 2.0 * r_out[2] * p - r_io[2] * zr[l];
      }
    }
  } else {
    for (int l = 0; l < L; ++l) {  // diamond; the repaired lanes' faces are set
      const double p = cell_psi[l];
      psi_of_cell[l] = p;
      if (o.repaired[l] != 0) continue;
      xr[l] = 2.0 * r_out[0] * p - r_io[0] * xr[l];
      if constexpr (Dim >= 2) yr[l] = 2.0 * r_out[1] * p - r_io[1] * yr[l];
      if constexpr (Dim >= 3) zr[l] = 2.0 * r_out[2] * p - r_io[2] * zr[l];
    }
  }
}

template <int Dim, SpatialScheme Scheme, bool Repair, bool Scaled>
SweepCounters refractive_impl(const Block& b, const RefractiveBatch& o) {
  SweepCounters counters;
  const int L = o.lanes, stride = o.stride;
  // The row buffer's cells are a cache line more than the lanes apart: a run of one
  // lane's values copied in or out at a power-of-two stride fell in a few sets.
  const std::ptrdiff_t row_stride = stride + kRowBufferPad;
  const auto nx = static_cast<std::ptrdiff_t>(b.nx), ny = static_cast<std::ptrdiff_t>(b.ny),
             nz = static_cast<std::ptrdiff_t>(b.nz);
  const bool px = o.positive[0], py = Dim < 2 || o.positive[1], pz = Dim < 3 || o.positive[2];
  const std::ptrdiff_t i0 = px ? 0 : nx - 1, di = px ? 1 : -1;
  const std::ptrdiff_t j0 = py ? 0 : ny - 1, dj = py ? 1 : -1;
  const std::ptrdiff_t k0 = pz ? 0 : nz - 1, dk = pz ? 1 : -1;
  for (std::ptrdiff_t kk = 0; kk < nz; ++kk) {
    const std::ptrdiff_t k = k0 + kk * dk;
    for (std::ptrdiff_t jj = 0; jj < ny; ++jj) {
      const std::ptrdiff_t j = j0 + jj * dj;
      double* const xr = o.x_face + (k * ny + j) * stride;
      const std::ptrdiff_t row = (k * ny + j) * nx;
      gather_row_psi(o, row, nx, row_stride);
      // The next row's, on their way while this row is solved (each lane's run is a few
      // lines, too short for the hardware's stream prefetch to find).
      if (jj + 1 < ny) {
        const std::ptrdiff_t next = row + dj * nx;
        for (int l = 0; l < L; ++l)
          for (std::ptrdiff_t i = 0; i < nx; i += 8) __builtin_prefetch(o.psi[l] + next + i, 1);
      }
      for (std::ptrdiff_t ii = 0; ii < nx; ++ii) {
        const std::ptrdiff_t i = i0 + ii * di;
        const std::ptrdiff_t c = (k * ny + j) * nx + i;
        double* const cell_psi = o.cell_psi;
        double* const psi_of_cell = o.row_psi + i * row_stride;
        double* const yr = o.y_face + (k * nx + i) * stride;
        double* const zr = o.z_face + (j * nx + i) * stride;
        const double e2 = o.eta2_cell[c];
        // eta^2 on the inflow and outflow face of each axis (shared by the lanes).
        const std::ptrdiff_t fx = (k * ny + j) * (nx + 1) + i, fy = (k * (ny + 1) + j) * nx + i,
                             fz = (k * ny + j) * nx + i;
        const double e_in[3] = {o.eta2_face[0][fx + (px ? 0 : 1)],
                                Dim >= 2 ? o.eta2_face[1][fy + (py ? 0 : nx)] : 1.0,
                                Dim >= 3 ? o.eta2_face[2][fz + (pz ? 0 : nx * ny)] : 1.0};
        const double e_out[3] = {o.eta2_face[0][fx + (px ? 1 : 0)],
                                 Dim >= 2 ? o.eta2_face[1][fy + (py ? nx : 0)] : 1.0,
                                 Dim >= 3 ? o.eta2_face[2][fz + (pz ? nx * ny : 0)] : 1.0};
        // Face ratios of the reconstruction, shared by the lanes: step out = r_out L,
        // diamond out = 2 r_out L - r_io L_in.
        double r_out[3] = {0.0, 0.0, 0.0}, r_io[3] = {0.0, 0.0, 0.0};
        for (int d = 0; d < Dim; ++d) r_out[d] = e_out[d] / e2, r_io[d] = e_out[d] / e_in[d];
        const double* g = o.gradient + 3 * c;
        prepare_cell<Dim, Scheme, Scaled>(o, c, g, xr, yr, zr, r_out, r_io, cell_psi, psi_of_cell);
        const LaneCouplings& lc = o.coupling;
        // Pass 2, lane by lane in upwind order: the angular inflow, then the cell value.
        // cell_psi holds this sweep's value of the lanes solved before in this cell
        // (Gauss-Seidel) and the previous sweep's of the others (a flow against the order:
        // a few faces per cell, where the discrete fluxes and omega . g disagree near
        // the extremes of omega . g), so the inflow needs no test of which.
        const std::uint16_t* order = o.order + c * L;
        const auto inflow_of = [&](int l) {
          const int s0 = l, s1 = L + l, s2 = 2 * L + l, s3 = 3 * L + l;  // its four slots
          static_assert(kOutflowFaces == 4, "the inflow below sums four faces in two pairs");
          return (o.rate[s0] * cell_psi[lc.from[s0]] + o.rate[s1] * cell_psi[lc.from[s1]]) +
                 (o.rate[s2] * cell_psi[lc.from[s2]] + o.rate[s3] * cell_psi[lc.from[s3]]);
        };
        for (int n = 0; n < L; ++n) {
          const int l = order[n];
          cell_psi[l] = (o.numerator[l] + inflow_of(l)) * o.denominator[l];
        }
        // Diamond: if any outflow came out negative (rare), the cell is solved again with
        // the repair lane by lane, since a repaired lane changes the inflow of the lanes
        // after it. Checked across lanes at once, so the ordered solve above carries no
        // test; where none is negative both ways give the same values.
        bool repair = false;
        if constexpr (Scheme == SpatialScheme::diamond && Repair) {
          int negative = 0;
#pragma omp simd reduction(| : negative)
          for (int l = 0; l < L; ++l) {
            const double p = cell_psi[l];
            bool below = 2.0 * r_out[0] * p - r_io[0] * xr[l] < 0.0;
            if constexpr (Dim >= 2) below = below || 2.0 * r_out[1] * p - r_io[1] * yr[l] < 0.0;
            if constexpr (Dim >= 3) below = below || 2.0 * r_out[2] * p - r_io[2] * zr[l] < 0.0;
            negative |= below ? 1 : 0;
          }
          repair = negative != 0;
        }
        if (repair)
          repair_cell<Dim>(o, L, order, cell_psi, psi_of_cell, xr, yr, zr, r_out, r_io, e_in, e_out,
                           e2, inflow_of, counters);
        // Pass 3: outflow faces, then the moments.
        write_outflow<Dim, Scheme>(o, repair, cell_psi, psi_of_cell, xr, yr, zr, r_out, r_io);
        add_cell_moments(o, ii, nx, i, di, c, row_stride, psi_of_cell);
      }
      scatter_row_psi(o, row, nx, row_stride);
    }
  }
  return counters;
}

template <int Dim, bool Scaled>
SweepCounters refractive_scheme(const Block& b, const RefractiveBatch& o, SpatialScheme scheme,
                                Fixup fixup) {
  if (scheme == SpatialScheme::step)
    return refractive_impl<Dim, SpatialScheme::step, false, Scaled>(b, o);
  return fixup == Fixup::on ? refractive_impl<Dim, SpatialScheme::diamond, true, Scaled>(b, o)
                            : refractive_impl<Dim, SpatialScheme::diamond, false, Scaled>(b, o);
}

template <int Dim>
SweepCounters refractive_order(const Block& b, const RefractiveBatch& o, SpatialScheme scheme,
                               Fixup fixup) {
  return o.face_ratio ? refractive_scheme<Dim, true>(b, o, scheme, fixup)
                      : refractive_scheme<Dim, false>(b, o, scheme, fixup);
}

}  // namespace

std::vector<std::uint16_t> upwind_orders(const double* direction, int lanes, const double* gradient,
                                         std::size_t cells, std::size_t row_cells) {
  const auto L = static_cast<std::size_t>(lanes);
  std::vector<std::uint16_t> orders(cells * L);
  std::vector<int> order(L), row_start(L);
  std::vector<double> key(L);
  for (int l = 0; l < lanes; ++l) order[static_cast<std::size_t>(l)] = l;
  for (std::size_t c = 0; c < cells; ++c) {
    const double* g = gradient + 3 * c;
    for (std::size_t l = 0; l < L; ++l) {
      const double* w = direction + 3 * l;
      key[l] = w[0] * g[0] + w[1] * g[1] + w[2] * g[2];
    }
    const bool row_begins = c % row_cells == 0;
    if (row_begins && c > 0) order = row_start;
    sort_by_key(order.data(), key.data(), lanes);
    if (row_begins) row_start = order;
    for (std::size_t n = 0; n < L; ++n) orders[c * L + n] = static_cast<std::uint16_t>(order[n]);
  }
  return orders;
}

SweepCounters sweep_batch_refractive(const Block& block, const RefractiveBatch& batch,
                                     int dimension, SpatialScheme scheme, Fixup fixup) {
  switch (dimension) {
    case 1:
      return refractive_order<1>(block, batch, scheme, fixup);
    case 2:
      return refractive_order<2>(block, batch, scheme, fixup);
    default:
      return refractive_order<3>(block, batch, scheme, fixup);
  }
}

}  // namespace ordinate::sweep
