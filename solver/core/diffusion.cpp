#include "solver/core/diffusion.hpp"

#include <algorithm>
#include <cmath>

namespace ordinate {

std::unique_ptr<DiffusionOperator> DiffusionOperator::make(SpatialScheme scheme, const mesh::StructuredGrid& grid,
                                                           const MaterialFields& materials,
                                                           const std::array<BoundarySpec, 6>& boundaries,
                                                           const std::vector<double>* extra_removal) {
  return scheme == SpatialScheme::diamond ? make_vertex_diffusion(grid, materials, boundaries, extra_removal)
                                          : make_upwind_diffusion(grid, materials, boundaries, extra_removal);
}

DiffusionOperator::DiffusionOperator(const mesh::StructuredGrid& grid, const MaterialFields& m,
                                     const std::array<BoundarySpec, 6>& boundaries,
                                     const std::vector<double>* extra_removal)
    : grid_(grid), cells_(grid.cell_count()), bins_(m.bins) {
  for (int a = 0; a < 3; ++a) periodic_[a] = a < grid.dimension() && boundaries[2 * a].kind == FaceKind::periodic;
  for (int f = 0; f < 6; ++f) reflective_[f] = f < 2 * grid.dimension() && boundaries[f].kind == FaceKind::reflective;
  // Voids: D is capped at the domain's extent (sigma_tr >= 1 / (3 L)), so that the
  // operator stays finite where the diffusion picture does not hold anyway.
  double extent = 0.0;
  for (int a = 0; a < grid.dimension(); ++a) extent = std::max(extent, grid.upper(a) - grid.lower(a));
  const double sigma_floor = 1.0 / (3.0 * extent);
  const std::size_t n = bins_ * cells_;
  removal_.resize(n);
  diffusion_.resize(n);
  for (std::size_t g = 0; g < bins_; ++g)
    for (std::size_t c = 0; c < cells_; ++c) {
      const std::size_t gc = g * cells_ + c;
      removal_[gc] = m.sigma_a[gc] + (extra_removal ? (*extra_removal)[gc] : 0.0);
      const double sigma_tr = removal_[gc] + m.sigma_s[gc] * (1.0 - m.hg_g[c]);
      diffusion_[gc] = 1.0 / (3.0 * std::max(sigma_tr, sigma_floor));
    }
}

void DiffusionOperator::finish(std::size_t unknowns, int half_bandwidth) {
  unknowns_ = unknowns;
  diagonal_.resize(bins_ * unknowns_);
  for (std::size_t g = 0; g < bins_; ++g) diagonal(g, diagonal_.data() + g * unknowns_);
  if (grid_.dimension() != 1 || periodic_[0]) return;
  // 1D: the band read off by probing with every (2k+1)-th unknown set (no two of them
  // share a row of the band), then LU-factored once; Jacobi-CG would need O(n)
  // iterations per solve.
  half_bandwidth_ = half_bandwidth;
  const std::size_t k = static_cast<std::size_t>(half_bandwidth), w = 2 * k + 1, nu = unknowns_;
  band_.assign(bins_ * nu * w, 0.0);
  std::vector<double> x(nu), y(nu);
  for (std::size_t g = 0; g < bins_; ++g) {
    double* band = band_.data() + g * nu * w;
    for (std::size_t s = 0; s < w; ++s) {
      for (std::size_t j = 0; j < nu; ++j) x[j] = j % w == s ? 1.0 : 0.0;
      apply(g, x.data(), y.data());
      for (std::size_t i = 0; i < nu; ++i) {
        // The column of colour s within the band of row i.
        const std::size_t first = i >= k ? i - k : 0;
        std::size_t j = first + (s + w - first % w) % w;
        if (j < nu && j <= i + k) band[i * w + (j + k - i)] = y[i];
      }
    }
    for (std::size_t i = 0; i < nu; ++i)  // Gaussian elimination: SPD, no pivoting
      for (std::size_t r = i + 1; r < std::min(nu, i + k + 1); ++r) {
        const double l = band[r * w + (i + k - r)] / band[i * w + k];
        band[r * w + (i + k - r)] = l;
        for (std::size_t c = i + 1; c < std::min(nu, i + k + 1); ++c) band[r * w + (c + k - r)] -= l * band[i * w + (c + k - i)];
      }
  }
}

void DiffusionOperator::banded_solve(std::size_t bin, double* x) const {
  const std::size_t k = static_cast<std::size_t>(half_bandwidth_), w = 2 * k + 1, nu = unknowns_;
  const double* band = band_.data() + bin * nu * w;
  for (std::size_t r = 0; r < nu; ++r)
    for (std::size_t i = r >= k ? r - k : 0; i < r; ++i) x[r] -= band[r * w + (i + k - r)] * x[i];
  for (std::size_t i = nu; i-- > 0;) {
    for (std::size_t c = i + 1; c < std::min(nu, i + k + 1); ++c) x[i] -= band[i * w + (c + k - i)] * x[c];
    x[i] /= band[i * w + k];
  }
}

int DiffusionOperator::solve(std::size_t bin, const double* cell_rhs, double* cell_e, double tolerance) const {
  const std::size_t n = unknowns_;
  std::vector<double> rhs(n), e(n, 0.0);
  restrict_rhs(cell_rhs, rhs.data());
  double rhs_norm = 0.0;
  for (double v : rhs) rhs_norm += v * v;
  rhs_norm = std::sqrt(rhs_norm);
  int iterations = 0;
  if (half_bandwidth_ > 0) {
    e = rhs;
    banded_solve(bin, e.data());
    iterations = 1;
  } else if (rhs_norm > 0.0) {
    // Jacobi-preconditioned conjugate gradients. The vertex form is singular in 2D and 3D
    // (the hourglass modes have no mean and no face-mean gradient), but the right-hand
    // side lies in its range and the prolongation drops that null space.
    const double* diag = diagonal_.data() + bin * n;
    std::vector<double> r = rhs, z(n), p(n), q(n);
    for (std::size_t c = 0; c < n; ++c) z[c] = r[c] / diag[c];
    p = z;
    double rz = 0.0;
    for (std::size_t c = 0; c < n; ++c) rz += r[c] * z[c];
    const int max_iterations = 10 * static_cast<int>(n) + 100;
    for (iterations = 1; iterations <= max_iterations; ++iterations) {
      apply(bin, p.data(), q.data());
      double pq = 0.0;
      for (std::size_t c = 0; c < n; ++c) pq += p[c] * q[c];
      if (!(pq > 0.0)) break;
      const double alpha = rz / pq;
      double rr = 0.0;
      for (std::size_t c = 0; c < n; ++c) {
        e[c] += alpha * p[c];
        r[c] -= alpha * q[c];
        rr += r[c] * r[c];
      }
      if (std::sqrt(rr) <= tolerance * rhs_norm) break;
      double rz_new = 0.0;
      for (std::size_t c = 0; c < n; ++c) {
        z[c] = r[c] / diag[c];
        rz_new += r[c] * z[c];
      }
      const double beta = rz_new / rz;
      rz = rz_new;
      for (std::size_t c = 0; c < n; ++c) p[c] = z[c] + beta * p[c];
    }
    iterations = std::min(iterations, max_iterations);
  }
  prolong(e.data(), cell_e);
  return iterations;
}

}  // namespace ordinate
