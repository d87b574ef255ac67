#pragma once
// Sums across the lanes of a batch, shared by the straight and the refracting kernels:
// a cell's moments are sums over its lanes, and how they are summed decides what they
// cost (a compiler's `omp simd reduction` ends each sum with W - 1 dependent scalar adds
// read back from a stored register).

#include <cstddef>
#include <type_traits>

namespace ordinate::sweep {

/// The sum of a register's lanes, pairwise: three dependent adds instead of W - 1.
template <std::ptrdiff_t W>
inline double lane_sum(const double (&v)[W]) {
  if constexpr (W == 1) {
    return v[0];
  } else {
    double half[W / 2];
    for (std::ptrdiff_t w = 0; w < W / 2; ++w) half[w] = v[w] + v[w + W / 2];
    return lane_sum<W / 2>(half);
  }
}

/// One block of R registers of terms from t0 for `Cells` cells (moments_by_term).
template <std::ptrdiff_t W, int Cells, int R>
[[gnu::always_inline]] inline void moment_block(const double* by_term, int padded, int terms,
                                                std::ptrdiff_t real, const double* const* psi,
                                                double* const* moments, int t0) {
  double acc[Cells][R][W] = {};
  for (std::ptrdiff_t l = 0; l < real; ++l) {
    const double* row = by_term + l * padded + t0;
    for (int r = 0; r < R; ++r)
      for (int n = 0; n < Cells; ++n) {
        const double p = psi[n][l];
#pragma omp simd
        for (std::ptrdiff_t w = 0; w < W; ++w) acc[n][r][w] += row[r * W + w] * p;
      }
  }
  for (int n = 0; n < Cells; ++n)
    for (int r = 0; r < R; ++r)
      for (std::ptrdiff_t w = 0; w < W; ++w) {
        const int t = t0 + r * static_cast<int>(W) + static_cast<int>(w);
        if (t < terms) moments[n][t] += acc[n][r][w];
      }
}

/// moments[n][t] += sum over lanes l < real of by_term[l][t] psi[n][l], for `Cells`
/// cells at once: registers of terms, each lane's psi broadcast into them, so every
/// multiply-add is independent of the other cells' and no sum runs across lanes.
/// `by_term` is [lane][terms rounded up to whole registers] (SweepBatch::by_term). Inlined
/// into the kernels (out of line it cost the output sweep ~20 %: measured).
template <std::ptrdiff_t W, int Cells>
[[gnu::always_inline]] inline void moments_by_term(const double* by_term, int terms,
                                                   std::ptrdiff_t real, const double* const* psi,
                                                   double* const* moments) {
  const int padded = (terms + static_cast<int>(W) - 1) / static_cast<int>(W) * static_cast<int>(W);
  // Four registers of terms at a time (two for many cells, whose accumulators must still
  // fit the register file), the remainder in one block (not register by register: a
  // block of one is a chain of dependent multiply-adds).
  constexpr int kTermBlock = Cells > 4 ? 2 : 4;
  int t0 = 0;
  for (; t0 + kTermBlock * static_cast<int>(W) <= padded; t0 += kTermBlock * static_cast<int>(W))
    moment_block<W, Cells, kTermBlock>(by_term, padded, terms, real, psi, moments, t0);
  switch ((padded - t0) / static_cast<int>(W)) {
    case 3:
      moment_block<W, Cells, 3>(by_term, padded, terms, real, psi, moments, t0);
      break;
    case 2:
      moment_block<W, Cells, 2>(by_term, padded, terms, real, psi, moments, t0);
      break;
    case 1:
      moment_block<W, Cells, 1>(by_term, padded, terms, real, psi, moments, t0);
      break;
    default:
      break;
  }
}

/// Calls f with std::integral_constant<int, cells> for a run-time 1 <= cells <= N.
template <int N, typename F>
inline void with_cells(int cells, F&& f) {
  if constexpr (N > 1) {
    if (cells == N) return f(std::integral_constant<int, N>{});
    return with_cells<N - 1>(cells, f);
  } else {
    f(std::integral_constant<int, 1>{});
  }
}

}  // namespace ordinate::sweep
