#include "solver/core/diffusion.hpp"

#include <algorithm>
#include <cmath>

namespace ordinate {

DiffusionOperator::DiffusionOperator(const mesh::StructuredGrid& grid, const MaterialFields& m,
                                     const std::array<BoundarySpec, 6>& boundaries,
                                     const std::vector<double>* extra_removal)
    : grid_(grid), cells_(grid.cell_count()) {
  const std::size_t nb = m.bins, nc = cells_;
  for (auto& c : coupling_) c.assign(nb * nc, 0.0);
  diagonal_.assign(nb * nc, 0.0);
  for (int a = 0; a < 3; ++a) periodic_[a] = a < grid.dimension() && boundaries[2 * a].kind == FaceKind::periodic;
  const auto n = grid.cell_counts();
  // Voids: D is capped at the domain's extent (sigma_tr >= 1 / (3 L)), so that the
  // operator stays finite where the diffusion picture does not hold anyway.
  double extent = 0.0;
  for (int a = 0; a < grid.dimension(); ++a) extent = std::max(extent, grid.upper(a) - grid.lower(a));
  const double sigma_floor = 1.0 / (3.0 * extent);
  auto coefficient = [&](std::size_t g, std::size_t c) {
    const double extra = extra_removal ? (*extra_removal)[g * nc + c] : 0.0;
    const double sigma_tr = m.sigma_a[g * nc + c] + extra + m.sigma_s[g * nc + c] * (1.0 - m.hg_g[c]);
    return 1.0 / (3.0 * std::max(sigma_tr, sigma_floor));
  };
  for (std::size_t g = 0; g < nb; ++g)
    for (std::size_t k = 0; k < n[2]; ++k)
      for (std::size_t j = 0; j < n[1]; ++j)
        for (std::size_t i = 0; i < n[0]; ++i) {
          const std::size_t c = grid.index(i, j, k), gc = g * nc + c;
          diagonal_[gc] += (m.sigma_a[gc] + (extra_removal ? (*extra_removal)[gc] : 0.0)) * grid.cell_volume();
          const std::size_t ijk[3] = {i, j, k};
          for (int a = 0; a < grid.dimension(); ++a) {
            const double h = grid.spacing(a), area = grid.face_area(a);
            const double d_here = coefficient(g, c);
            if (ijk[a] == 0 && !periodic_[a] && boundaries[2 * a].kind == FaceKind::vacuum)
              diagonal_[gc] += area / (h / (2.0 * d_here) + 2.0);  // Marshak: J = e_face / 2
            const bool last = ijk[a] + 1 == n[a];
            if (last && !periodic_[a]) {
              if (boundaries[2 * a + 1].kind == FaceKind::vacuum) diagonal_[gc] += area / (h / (2.0 * d_here) + 2.0);
              continue;
            }
            std::size_t nijk[3] = {i, j, k};
            nijk[a] = last ? 0 : ijk[a] + 1;
            const std::size_t nbr = grid.index(nijk[0], nijk[1], nijk[2]);
            const double d_there = coefficient(g, nbr);
            const double conductance = area / (h / (2.0 * d_here) + h / (2.0 * d_there));
            coupling_[a][gc] = conductance;
            diagonal_[gc] += conductance;
            diagonal_[g * nc + nbr] += conductance;
          }
        }
  // Isotropic and beam faces are vacuum for the error equation; Marshak there too.
  for (int f = 0; f < 2 * grid.dimension(); ++f) {
    if (boundaries[f].kind != FaceKind::isotropic && boundaries[f].kind != FaceKind::beam) continue;
    const int a = f / 2;
    const double h = grid.spacing(a), area = grid.face_area(a);
    for (std::size_t g = 0; g < nb; ++g)
      for (std::size_t k = 0; k < n[2]; ++k)
        for (std::size_t j = 0; j < n[1]; ++j)
          for (std::size_t i = 0; i < n[0]; ++i) {
            const std::size_t ijk[3] = {i, j, k};
            if (ijk[a] != (f % 2 ? n[a] - 1 : 0)) continue;
            const std::size_t c = grid.index(i, j, k);
            diagonal_[g * nc + c] += area / (h / (2.0 * coefficient(g, c)) + 2.0);
          }
  }
}

void DiffusionOperator::apply(std::size_t bin, const double* x, double* y) const {
  // y = D x - sum over faces of the conductance times the neighbour's x. Axis by axis,
  // as contiguous runs of cells (rows along x, planes of rows along y and z), so that the
  // loops vectorize; coupling_[a][c] joins c to its + neighbour (the last cell of a
  // periodic axis to the first).
  const auto n = grid_.cell_counts();
  const std::size_t base = bin * cells_;
  const double* d = diagonal_.data() + base;
  for (std::size_t c = 0; c < cells_; ++c) y[c] = d[c] * x[c];
  for (int a = 0; a < grid_.dimension(); ++a) {
    const double* w = coupling_[a].data() + base;
    const std::size_t stride = a == 0 ? 1 : a == 1 ? n[0] : n[0] * n[1];
    const std::size_t count = n[static_cast<std::size_t>(a)], block = stride * count;
    for (std::size_t outer = 0; outer < cells_; outer += block) {
      // Pairs (c, c + stride) inside the block: both directions of the coupling.
      const std::size_t first = outer, pairs = (count - 1) * stride;
#pragma omp simd
      for (std::size_t q = 0; q < pairs; ++q) y[first + q] -= w[first + q] * x[first + q + stride];
#pragma omp simd
      for (std::size_t q = 0; q < pairs; ++q) y[first + q + stride] -= w[first + q] * x[first + q];
      if (periodic_[a])  // the last layer joins the first
        for (std::size_t q = 0; q < stride; ++q) {
          const std::size_t last = first + pairs + q, wrap = first + q;
          y[last] -= w[last] * x[wrap];
          y[wrap] -= w[last] * x[last];
        }
    }
  }
}

int DiffusionOperator::solve(std::size_t bin, const double* rhs, double* e, double tolerance) const {
  const std::size_t n = cells_, base = bin * cells_;
  if (grid_.dimension() == 1 && !periodic_[0]) {
    // Tridiagonal: the Thomas algorithm solves it exactly in O(n), where Jacobi-CG
    // would need O(n) iterations.
    std::vector<double> c_prime(n), d_prime(n);
    const double* upper = coupling_[0].data() + base;
    for (std::size_t i = 0; i < n; ++i) {
      const double lower = i ? -upper[i - 1] : 0.0;
      const double denom = diagonal_[base + i] - (i ? lower * c_prime[i - 1] : 0.0);
      c_prime[i] = i + 1 < n ? -upper[i] / denom : 0.0;
      d_prime[i] = (rhs[i] - (i ? lower * d_prime[i - 1] : 0.0)) / denom;
    }
    for (std::size_t i = n; i-- > 0;) e[i] = d_prime[i] - (i + 1 < n ? c_prime[i] * e[i + 1] : 0.0);
    return 1;
  }
  std::vector<double> r(rhs, rhs + n), z(n), p(n), q(n);
  std::fill(e, e + n, 0.0);
  double rhs_norm = 0.0;
  for (double v : r) rhs_norm += v * v;
  rhs_norm = std::sqrt(rhs_norm);
  if (rhs_norm == 0.0) return 0;
  for (std::size_t c = 0; c < n; ++c) z[c] = r[c] / diagonal_[base + c];
  p = z;
  double rz = 0.0;
  for (std::size_t c = 0; c < n; ++c) rz += r[c] * z[c];
  const int max_iterations = 10 * static_cast<int>(n) + 100;
  for (int it = 1; it <= max_iterations; ++it) {
    apply(bin, p.data(), q.data());
    double pq = 0.0;
    for (std::size_t c = 0; c < n; ++c) pq += p[c] * q[c];
    const double alpha = rz / pq;
    double rr = 0.0;
    for (std::size_t c = 0; c < n; ++c) {
      e[c] += alpha * p[c];
      r[c] -= alpha * q[c];
      rr += r[c] * r[c];
    }
    if (std::sqrt(rr) <= tolerance * rhs_norm) return it;
    double rz_new = 0.0;
    for (std::size_t c = 0; c < n; ++c) {
      z[c] = r[c] / diagonal_[base + c];
      rz_new += r[c] * z[c];
    }
    const double beta = rz_new / rz;
    rz = rz_new;
    for (std::size_t c = 0; c < n; ++c) p[c] = z[c] + beta * p[c];
  }
  return max_iterations;
}

}  // namespace ordinate
