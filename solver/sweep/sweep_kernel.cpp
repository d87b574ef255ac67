#include "solver/sweep/sweep_kernel.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <type_traits>

#include "solver/sweep/lane_sums.hpp"

namespace ordinate::sweep {
namespace {

/// Diamond outflow repair of one lane: faces whose outflow would be negative get zero
/// outflow and the cell value is recomputed from the balance; repeats until no face is
/// negative.
template <int Dim>
inline double diamond_fixup(double q, double sigma_t, const double (&a)[3], const double (&in)[3],
                            double (&out)[3]) {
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
  return psi;
}

/// The harmonic source of up to kSourceRegisters registers of lanes, q = sum over terms
/// of value[s] basis[s][lane]: terms outermost, so each term's value is broadcast once
/// and feeds `R` independent multiply-adds. A matrix-vector product is bound by its
/// loads; a register of lanes at a time (the form before) loaded the value again for
/// every register and ran four chains per register.
constexpr int kSourceRegisters = 8;
constexpr int kGroup = kHarmonicGroup;

template <std::ptrdiff_t W, int R, int Cells>
inline void source_block(const double* const* value, int terms, const double* basis,
                         std::ptrdiff_t stride, double* const* q) {
  double acc[Cells][R][W] = {};
  for (int s = 0; s < terms; ++s) {
    const double* row = basis + s * stride;
    for (int r = 0; r < R; ++r) {
      for (int c = 0; c < Cells; ++c) {
        const double v = value[c][s];
#pragma omp simd
        for (std::ptrdiff_t w = 0; w < W; ++w) acc[c][r][w] += v * row[r * W + w];
      }
    }
  }
  for (int c = 0; c < Cells; ++c)
    for (int r = 0; r < R; ++r) {
#pragma omp simd
      for (std::ptrdiff_t w = 0; w < W; ++w) q[c][r * W + w] = acc[c][r][w];
    }
}

/// The harmonic source of `Cells` cells (1, or 2 neighbours along x): each register of
/// basis values, loaded once, feeds every cell's multiply-add, so a pair of cells needs
/// half the loads per multiply-add (a matrix-vector product is bound by its loads).
template <std::ptrdiff_t W, int Cells>
inline void source_registers(const double* const* value, int terms, const double* basis,
                             std::ptrdiff_t stride, double* const* q, int registers) {
  switch (registers) {
    case 1:
      return source_block<W, 1, Cells>(value, terms, basis, stride, q);
    case 2:
      return source_block<W, 2, Cells>(value, terms, basis, stride, q);
    case 3:
      return source_block<W, 3, Cells>(value, terms, basis, stride, q);
    case 4:
      return source_block<W, 4, Cells>(value, terms, basis, stride, q);
    case 5:
      return source_block<W, 5, Cells>(value, terms, basis, stride, q);
    case 6:
      return source_block<W, 6, Cells>(value, terms, basis, stride, q);
    case 7:
      return source_block<W, 7, Cells>(value, terms, basis, stride, q);
    default:
      return source_block<W, 8, Cells>(value, terms, basis, stride, q);
  }
}

template <std::ptrdiff_t W, int Cells>
inline void harmonic_source(const double* const* value, int terms, const double* basis,
                            std::ptrdiff_t lanes, double* const* q) {
  // Up to eight registers of lanes at a time: a pair's 16 accumulators still fit the 32
  // vector registers (measured: four at a time for a pair was 10 % slower, its last
  // block of one register a latency-bound chain).
  constexpr int kRegisters = Cells <= 2 ? kSourceRegisters : Cells <= 4 ? 5 : 3;
  for (std::ptrdiff_t v = 0; v < lanes; v += kRegisters * W) {
    double* part[Cells];
    for (int c = 0; c < Cells; ++c) part[c] = q[c] + v;
    source_registers<W, Cells>(
        value, terms, basis + v, lanes, part,
        static_cast<int>(std::min<std::ptrdiff_t>(kRegisters, (lanes - v) / W)));
  }
}

/// Which per-lane rows a batch reads: none, its own angular source (a transient's history,
/// a directional emission), or that and its own sigma_t (sigma_a(omega)).
enum class LaneRows { none, source, source_and_sigma };

/// Copies each lane's own source (and sigma_t) row of cells into the row buffers
/// [cell][lane], which the cell loop then reads a register at a time.
template <LaneRows Rows>
inline void gather_lane_rows(const BatchSweep& o, std::ptrdiff_t row, std::ptrdiff_t nx,
                             std::ptrdiff_t L, std::ptrdiff_t Ls) {
  for (std::ptrdiff_t l = 0; l < L; ++l) {
    const double* own = o.angular_source[l] + row;
    for (std::ptrdiff_t i = 0; i < nx; ++i) o.row_source[i * Ls + l] = own[i];
    if constexpr (Rows == LaneRows::source_and_sigma) {
      const double* sigma = o.sigma_t_of[l] + row;
      for (std::ptrdiff_t i = 0; i < nx; ++i) o.row_sigma[i * Ls + l] = sigma[i];
    }
  }
}

/// Copies the row buffer's psi [cell][lane] out to each real lane's own row of cells.
inline void scatter_lane_rows(const BatchSweep& o, std::ptrdiff_t row, std::ptrdiff_t nx,
                              std::ptrdiff_t real, std::ptrdiff_t Ls) {
  for (std::ptrdiff_t l = 0; l < real; ++l) {
    double* const out = o.angular_flux[l] + row;
    for (std::ptrdiff_t i = 0; i < nx; ++i) out[i] = o.row_flux[i * Ls + l];
  }
}

/// The diamond fixup of the lanes whose outflow came out negative (rare: lane by lane):
/// each such lane's psi and outflow again with the negative faces set to zero. Returns
/// the change of the one-term moment (WithMoment), to add to the cell's sum.
template <int Dim, bool WithMoment, class Source, class Sigma>
inline double repair_lanes(const BatchSweep& o, std::ptrdiff_t L, double* pv, double* xr,
                           double* yr, double* zr, const double* mb0, const Source& lane_source,
                           const Sigma& lane_sigma, SweepCounters& counters) {
  double change = 0.0;
  for (std::ptrdiff_t l = 0; l < L; ++l) {
    const double p = pv[l];
    const bool bad = 2.0 * p - xr[l] < 0.0 || (Dim >= 2 && 2.0 * p - yr[l] < 0.0) ||
                     (Dim >= 3 && 2.0 * p - zr[l] < 0.0);
    if (!bad) continue;
    const double a[3] = {o.coefficient[0][l], Dim >= 2 ? o.coefficient[1][l] : 0.0,
                         Dim >= 3 ? o.coefficient[2][l] : 0.0};
    const double in[3] = {xr[l], Dim >= 2 ? yr[l] : 0.0, Dim >= 3 ? zr[l] : 0.0};
    double out[3] = {0.0, 0.0, 0.0};
    pv[l] = diamond_fixup<Dim>(lane_source(l), lane_sigma(l), a, in, out);
    if constexpr (WithMoment) change += mb0[l] * (pv[l] - p);
    xr[l] = out[0];
    if constexpr (Dim >= 2) yr[l] = out[1];
    if constexpr (Dim >= 3) zr[l] = out[2];
    ++counters.negative_fixups;
  }
  return change;
}

/// m[t] += sum over lanes of basis[t][lane] psi[lane], term by term (few terms).
template <std::ptrdiff_t W>
inline void moments_by_lane(const double* moment_basis, int terms, std::ptrdiff_t L,
                            const double* psi, double* m) {
  for (int t = 0; t < terms; ++t) {
    const double* basis = moment_basis + t * L;
    double acc[W] = {};
    for (std::ptrdiff_t v = 0; v < L; v += W) {
#pragma omp simd
      for (std::ptrdiff_t w = 0; w < W; ++w) acc[w] += basis[v + w] * psi[v + w];
    }
    m[t] += lane_sum<W>(acc);
  }
}

/// What every cell of one batch's sweep reads besides the job: the lanes' counts, the
/// closure coefficients a |omega_a| / d_a (a = 2 diamond, 1 step) and their sum, and the
/// scratch of a group of cells along x (harmonic sources: their source and psi).
struct BatchLanes {
  std::ptrdiff_t L, Ls, real;  // lanes, the row buffers' cell stride, lanes with a moment
  int s_terms, k_terms;
  const double *cx, *cy, *cz, *leak;
  double* group_q[kGroup];
  double* group_psi[kGroup];
};

template <int Dim, SpatialScheme Scheme, bool Repair, int S, int K, LaneRows Rows, bool Store>
[[gnu::always_inline]] inline double solve_cell(const BatchSweep& o, const BatchLanes& z,
                                                std::ptrdiff_t c, std::ptrdiff_t i,
                                                std::ptrdiff_t j, std::ptrdiff_t k,
                                                std::ptrdiff_t nx, double* xr, const double* qv,
                                                double* pv, SweepCounters& counters) {
  constexpr std::ptrdiff_t W = kLaneWidth;
  const std::ptrdiff_t L = z.L, Ls = z.Ls;
  const int s_terms = z.s_terms;
  const double *cx = z.cx, *cy = z.cy, *cz = z.cz, *leak = z.leak;
  double* const yr = o.y_face + (k * nx + i) * L;
  double* const zr = o.z_face + (j * nx + i) * L;
  const double src0 = o.source[c * s_terms];
  constexpr bool own_sigma = Rows == LaneRows::source_and_sigma;
  [[maybe_unused]] const double* const own =
      Rows != LaneRows::none ? o.row_source + i * Ls : nullptr;
  [[maybe_unused]] const double* const sigma_of = own_sigma ? o.row_sigma + i * Ls : nullptr;
  auto lane_source = [&](std::ptrdiff_t l) {
    double v = S == 1 ? src0 * o.source_basis[l] : qv[l];
    if constexpr (Rows != LaneRows::none) v += own[l];
    return v;
  };
  const double shared_sigma = own_sigma ? 0.0 : o.sigma_t[c];
  // One pass over the lanes, a register at a time: solve, write the outflow,
  // accumulate the moment. A diamond lane whose outflow would be negative keeps
  // its inflow in the face arrays for the repair below, which is rare and runs
  // lane by lane.
  int negative[W] = {};
  double part[W] = {};
  const double* const mb0 = o.moment_basis;
  for (std::ptrdiff_t v = 0; v < L; v += W) {
#pragma omp simd
    for (std::ptrdiff_t w = 0; w < W; ++w) {
      const std::ptrdiff_t l = v + w;
      const double sigma = own_sigma ? sigma_of[l] : shared_sigma;
      const double in_x = xr[l];
      const double in_y = Dim >= 2 ? yr[l] : 0.0;
      const double in_z = Dim >= 3 ? zr[l] : 0.0;
      // The reciprocal does not depend on the upwind value, so computing it apart
      // keeps the division off the cell-to-cell dependency chain along x.
      const double inverse = 1.0 / (sigma + leak[l]);
      const double p = (lane_source(l) + cy[l] * in_y + cz[l] * in_z + cx[l] * in_x) * inverse;
      pv[l] = p;
      if constexpr (K == 1) part[w] += mb0[l] * p;
      if constexpr (Scheme == SpatialScheme::step) {
        xr[l] = p;
        if constexpr (Dim >= 2) yr[l] = p;
        if constexpr (Dim >= 3) zr[l] = p;
      } else {
        const double out_x = 2.0 * p - in_x, out_y = 2.0 * p - in_y, out_z = 2.0 * p - in_z;
        // Bitwise, not short-circuit, so that the lane loop stays one vector body.
        int bad = 0;
        if constexpr (Repair) {
          bad = static_cast<int>(out_x < 0.0);
          if constexpr (Dim >= 2) bad |= static_cast<int>(out_y < 0.0);
          if constexpr (Dim >= 3) bad |= static_cast<int>(out_z < 0.0);
        }
        xr[l] = bad ? in_x : out_x;
        if constexpr (Dim >= 2) yr[l] = bad ? in_y : out_y;
        if constexpr (Dim >= 3) zr[l] = bad ? in_z : out_z;
        negative[w] |= bad;
      }
    }
  }
  double sum = lane_sum<W>(part);
  [[maybe_unused]] int any_negative = 0;
  for (int w = 0; w < W; ++w) any_negative |= negative[w];
  if constexpr (Scheme == SpatialScheme::diamond && Repair) {
    if (any_negative)
      sum += repair_lanes<Dim, K == 1>(
          o, L, pv, xr, yr, zr, mb0, lane_source,
          [&](std::ptrdiff_t l) { return own_sigma ? sigma_of[l] : shared_sigma; }, counters);
  }
  if constexpr (Store) {
    double* const flux = o.row_flux + i * Ls;
#pragma omp simd
    for (std::ptrdiff_t l = 0; l < L; ++l) flux[l] = pv[l];
  }
  return sum;
}

template <int Dim, SpatialScheme Scheme, bool Repair, int S, int K, LaneRows Rows, bool Store>
[[gnu::always_inline]] inline void sweep_row(const BatchSweep& o, const BatchLanes& z,
                                             std::ptrdiff_t j, std::ptrdiff_t k, std::ptrdiff_t nx,
                                             std::ptrdiff_t ny, std::ptrdiff_t i0,
                                             std::ptrdiff_t di, SweepCounters& counters) {
  constexpr std::ptrdiff_t W = kLaneWidth;
  const std::ptrdiff_t L = z.L, Ls = z.Ls, real = z.real;
  const int s_terms = z.s_terms, k_terms = z.k_terms;
  double* const xr = o.x_face + (k * ny + j) * L;
  const std::ptrdiff_t row = (k * ny + j) * nx;
  if constexpr (Rows != LaneRows::none) gather_lane_rows<Rows>(o, row, nx, L, Ls);
  // Harmonic sources (S == 0: the term count read at run time) and the output
  // moments (K == 10: G, F, P) go by groups of kGroup neighbouring cells along x: the
  // group's source is one product whose basis loads serve every cell, the cells are
  // then solved one after the other (each takes the one before's outflow), and their
  // moments are accumulated together the same way. Each cell's sums run in the same
  // order as alone, so grouping does not change the results.
  constexpr std::ptrdiff_t kStep = S == 0 || K == 10 ? kGroup : 1;
  for (std::ptrdiff_t ii = 0; ii < nx; ii += kStep) {
    const int cells = static_cast<int>(std::min(kStep, nx - ii));
    std::ptrdiff_t cell[kGroup] = {};
    for (int n = 0; n < cells; ++n) cell[n] = row + i0 + (ii + n) * di;
    double* const* qs = z.group_q;
    double* const* ps = z.group_psi;
    if constexpr (S != 1) {
      // The emission and scattering source of each lane: a small matrix-vector
      // product of the cell's moments with the lanes' basis values (isotropic: one
      // broadcast value, folded into the lane loop).
      const double* src[kGroup] = {};
      for (int n = 0; n < cells; ++n) src[n] = o.source + cell[n] * s_terms;
      with_cells<kGroup>(cells, [&](auto count) {
        harmonic_source<W, decltype(count)::value>(src, s_terms, o.source_basis, L, qs);
      });
    }
    double sums[kGroup] = {};
    for (int n = 0; n < cells; ++n)
      sums[n] = solve_cell<Dim, Scheme, Repair, S, K, Rows, Store>(
          o, z, cell[n], cell[n] - row, j, k, nx, xr, qs[n], ps[n], counters);
    if constexpr (K == 1) {
      for (int n = 0; n < cells; ++n) o.moments[cell[n] * k_terms] += sums[n];
    } else if (o.moment_basis_by_term) {
      // Registers of terms, each lane's psi broadcast into them: L independent
      // multiply-adds per register and no sum across lanes.
      double* m[kGroup];
      for (int n = 0; n < cells; ++n) m[n] = o.moments + cell[n] * k_terms;
      with_cells<kGroup>(cells, [&](auto count) {
        moments_by_term<W, decltype(count)::value>(o.moment_basis_by_term, k_terms, real, ps, m);
      });
    } else {
      for (int n = 0; n < cells; ++n)
        moments_by_lane<W>(o.moment_basis, k_terms, L, ps[n], o.moments + cell[n] * k_terms);
    }
  }
  if constexpr (Store) scatter_lane_rows(o, row, nx, real, Ls);
}

/// S, K: source and moment term counts known at compile time (0: read from the batch).
/// Rows: the per-lane rows read. Store: psi written back.
/// Per-lane rows go through lane-innermost row buffers, an x-row at a time: the lanes'
/// rows are a whole grid apart (a multiple of 4 KiB on the usual grids), so reading and
/// writing them a value per lane per cell put every lane's line in one L1 set. The
/// buffers' cells are kRowBufferPad doubles more than the lanes apart, so that copying a
/// lane's row into them does not put every cell's line in a few sets either.
template <int Dim, SpatialScheme Scheme, bool Repair, int S, int K, LaneRows Rows, bool Store>
SweepCounters batch_impl(const Block& b, const BatchSweep& o) {
  SweepCounters counters;
  const std::ptrdiff_t L = o.lanes;
  const std::ptrdiff_t Ls = L + kRowBufferPad;  // the row buffers' cell stride
  // Padding lanes carry no moment (their basis is zero): sums by lane skip them.
  const std::ptrdiff_t real = o.real_lanes > 0 ? o.real_lanes : L;
  const int s_terms = S > 0 ? S : o.source_terms;
  const int k_terms = K > 0 ? K : o.moment_terms;
  constexpr double kClosure = Scheme == SpatialScheme::diamond ? 2.0 : 1.0;
  double* const cx = o.scratch;
  double* const cy = cx + L;
  double* const cz = cy + L;
  double* const leak = cz + L;
  double* const q = leak + L;
  double* const psi = q + L;
  // Further cells of a group along x (harmonic sources): their source and psi.
  BatchLanes z{L, Ls, real, s_terms, k_terms, cx, cy, cz, leak, {}, {}};
  for (int n = 0; n < kGroup; ++n) z.group_q[n] = q + 2 * n * L, z.group_psi[n] = psi + 2 * n * L;
  for (std::ptrdiff_t l = 0; l < L; ++l) {
    cx[l] = kClosure * o.coefficient[0][l];
    cy[l] = Dim >= 2 ? kClosure * o.coefficient[1][l] : 0.0;
    cz[l] = Dim >= 3 ? kClosure * o.coefficient[2][l] : 0.0;
    leak[l] = cx[l] + cy[l] + cz[l];
  }
  const auto nx = static_cast<std::ptrdiff_t>(b.nx), ny = static_cast<std::ptrdiff_t>(b.ny),
             nz = static_cast<std::ptrdiff_t>(b.nz);
  const std::ptrdiff_t i0 = o.positive[0] ? 0 : nx - 1, di = o.positive[0] ? 1 : -1;
  const std::ptrdiff_t j0 = (Dim < 2 || o.positive[1]) ? 0 : ny - 1,
                       dj = (Dim < 2 || o.positive[1]) ? 1 : -1;
  const std::ptrdiff_t k0 = (Dim < 3 || o.positive[2]) ? 0 : nz - 1,
                       dk = (Dim < 3 || o.positive[2]) ? 1 : -1;

  for (std::ptrdiff_t kk = 0; kk < nz; ++kk)
    for (std::ptrdiff_t jj = 0; jj < ny; ++jj)
      sweep_row<Dim, Scheme, Repair, S, K, Rows, Store>(o, z, j0 + jj * dj, k0 + kk * dk, nx, ny,
                                                        i0, di, counters);
  return counters;
}

template <int Dim, SpatialScheme Scheme, bool Repair, LaneRows Rows, bool Store>
SweepCounters dispatch_terms(const Block& b, const BatchSweep& o) {
  if (o.source_terms == 1 && o.moment_terms == 1)
    return batch_impl<Dim, Scheme, Repair, 1, 1, Rows, Store>(b, o);
  if (o.source_terms == 1 && o.moment_terms == 10)
    return batch_impl<Dim, Scheme, Repair, 1, 10, Rows, Store>(b, o);
  return batch_impl<Dim, Scheme, Repair, 0, 0, Rows, Store>(b, o);
}

template <int Dim, SpatialScheme Scheme, bool Repair, LaneRows Rows>
SweepCounters dispatch_store(const Block& b, const BatchSweep& o) {
  return o.angular_flux ? dispatch_terms<Dim, Scheme, Repair, Rows, true>(b, o)
                        : dispatch_terms<Dim, Scheme, Repair, Rows, false>(b, o);
}

template <int Dim, SpatialScheme Scheme, bool Repair>
SweepCounters dispatch_rows(const Block& b, const BatchSweep& o) {
  // Per-ordinate rows (sigma_a(omega), directional emission, the time history) are read
  // row by row; a scene without them runs the kernel that never touches them, and one
  // whose sigma_t is shared by the ordinates reads it once per cell.
  if (!o.angular_source) return dispatch_store<Dim, Scheme, Repair, LaneRows::none>(b, o);
  if (!o.sigma_t_of) return dispatch_store<Dim, Scheme, Repair, LaneRows::source>(b, o);
  return dispatch_store<Dim, Scheme, Repair, LaneRows::source_and_sigma>(b, o);
}

template <int Dim>
SweepCounters dispatch_scheme(const Block& b, const BatchSweep& o, SpatialScheme scheme,
                              Fixup fixup) {
  if (scheme == SpatialScheme::step) return dispatch_rows<Dim, SpatialScheme::step, false>(b, o);
  return fixup == Fixup::on ? dispatch_rows<Dim, SpatialScheme::diamond, true>(b, o)
                            : dispatch_rows<Dim, SpatialScheme::diamond, false>(b, o);
}

}  // namespace

SweepCounters sweep_batch(const Block& block, const BatchSweep& batch, int dimension,
                          SpatialScheme scheme, Fixup fixup) {
  switch (dimension) {
    case 1:
      return dispatch_scheme<1>(block, batch, scheme, fixup);
    case 2:
      return dispatch_scheme<2>(block, batch, scheme, fixup);
    default:
      return dispatch_scheme<3>(block, batch, scheme, fixup);
  }
}

}  // namespace ordinate::sweep
