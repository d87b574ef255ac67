// The DSA diffusion form consistent with diamond differencing (see diffusion.hpp):
//   A = sum over cells V [ sigma_a (P e)^2 + D sum_a (G_a e)^2 ] + sum over vacuum faces
//       (area / 2) e_face^2   (as a quadratic form; Marshak: net current e / 2 out),
// e on the cell vertices, P e the mean of a cell's 2^d corners, G_a e the mean over its
// + face minus the mean over its - face, divided by h_a. The right-hand side is
// restricted by P^T and the correction prolonged by P, so its Fourier symbol is
// sigma_a + sum_a (4D/h^2) tan^2(t_a/2), the P1 limit of diamond (Alcouffe's
// edge-centred diffusion in 1D).
#include <algorithm>
#include <array>
#include <utility>

#include "solver/core/diffusion.hpp"

namespace ordinate {
namespace {

class VertexDiffusion final : public DiffusionOperator {
 public:
  VertexDiffusion(const mesh::StructuredGrid& grid, DiffusionCoefficients coefficients,
                  const std::array<BoundarySpec, 6>& boundaries)
      : DiffusionOperator(grid, std::move(coefficients), boundaries),
        dimension_(grid.dimension()),
        corners_(1 << dimension_),
        face_corners_(corners_ / 2) {
    const auto n = grid.cell_counts();
    for (int a = 0; a < 3; ++a) vertices_[a] = a < dimension_ ? n[a] + (periodic(a) ? 0 : 1) : 1;
    corner_.resize(cells_ * static_cast<std::size_t>(corners_));
    for (std::size_t k = 0; k < n[2]; ++k)
      for (std::size_t j = 0; j < n[1]; ++j)
        for (std::size_t i = 0; i < n[0]; ++i) {
          const std::size_t c = grid.index(i, j, k), ijk[3] = {i, j, k};
          for (int q = 0; q < corners_; ++q) {
            std::size_t v[3] = {0, 0, 0};
            for (int a = 0; a < dimension_; ++a) v[a] = (ijk[a] + ((q >> a) & 1)) % vertices_[a];
            corner_[c * static_cast<std::size_t>(corners_) + static_cast<std::size_t>(q)] =
                vertex(v[0], v[1], v[2]);
          }
        }
    // Marshak on vacuum-type faces, e_face the mean of the face's corners (a lumped
    // face term lets the boundary's hourglass modes through: rate 0.37 instead of 0.15
    // on a 2D box of cells 10 mean free paths thick).
    for (int f = 0; f < 2 * dimension_; ++f) {
      const int a = f / 2;
      if (periodic(a) || reflective(f)) continue;
      for (std::size_t c = 0; c < cells_; ++c) {
        const std::size_t i = c % n[0], j = (c / n[0]) % n[1], k = c / (n[0] * n[1]),
                          ijk[3] = {i, j, k};
        if (ijk[a] != (f % 2 ? n[a] - 1 : 0)) continue;
        VacuumFace face{0.5 * grid.face_area(a) / (face_corners_ * face_corners_), {}};
        int q_face = 0;
        for (int q = 0; q < corners_; ++q)
          if (((q >> a) & 1) == f % 2)
            face.vertex[q_face++] =
                corner_[c * static_cast<std::size_t>(corners_) + static_cast<std::size_t>(q)];
        vacuum_faces_.push_back(face);
      }
    }
    row_ = n[0] + 1;
    const double volume = grid.cell_volume(), corners2 = static_cast<double>(corners_) * corners_;
    for (int a = 0; a < dimension_; ++a)
      diffusion_weight_[a] = 4.0 * volume / (corners2 * grid.spacing(a) * grid.spacing(a));
    const std::size_t rows = n[1] * n[2];
    removal_by_row_.assign(bins_ * rows * row_, 0.0);
    diffusion_by_row_.assign(bins_ * rows * row_, 0.0);
    for (std::size_t g = 0; g < bins_; ++g)
      for (std::size_t r = 0; r < rows; ++r)
        for (std::size_t i = 0; i < n[0]; ++i) {
          const std::size_t c = g * cells_ + r * n[0] + i, at = (g * rows + r) * row_ + i;
          removal_by_row_[at] = volume / corners2 * removal_[c];
          diffusion_by_row_[at] = diffusion_[c];
        }
    finish(vertices_[0] * vertices_[1] * vertices_[2], 1);
  }

  void apply(std::size_t bin, const double* x, double* y) const override {
    // A = P^T (sigma V) P + sum_a G_a^T (D V) G_a, with P = S_z S_y S_x / 2^d and
    // G_a = D_a prod_{b != a} S_b / (2^(d-1) h_a), where S_b sums and D_b differences the
    // two vertices of each cell along axis b. One layer of cells at a time: its (up to)
    // two vertex planes are summed and differenced across y and z per vertex, then along
    // x per cell, weighted, and the transposes added back into the same planes. A layer's
    // fields (a few planes) stay in L1/L2, and each step is one loop over the whole layer:
    // the rows are padded to `row_` values, the last column of a non-periodic x being the
    // extra vertex and that of a periodic x a copy of vertex 0, with a zero weight, so no
    // loop stops at a row's end (loops of one row, 33 values, spent most of their time
    // in loop overhead).
    const int d = dimension_;
    const std::size_t nx = grid_.cells(0), ny = d >= 2 ? grid_.cells(1) : 1,
                      nz = d >= 3 ? grid_.cells(2) : 1;
    const std::size_t nvx = vertices_[0], nvy = vertices_[1], nvz = vertices_[2];
    const std::size_t R = row_, layer = ny * R;
    const bool padded = R != nvx;  // periodic x: rows copied in and out
    thread_local std::vector<double> scratch;
    // ss, ds, sd per vertex of the layer's rows (one row more, zero, for the last cell
    // row's padding column); w0, wx, wy, wz per cell with a zero before the first.
    scratch.assign(3 * (layer + R) + 4 * (layer + 1), 0.0);
    double* const ss = scratch.data();
    double* const ds = ss + layer + R;
    double* const sd = ds + layer + R;
    double* const w0 = sd + layer + R;
    double* const wx = w0 + layer + 1;
    double* const wy = wx + layer + 1;
    double* const wz = wy + layer + 1;
    const double* ca = diffusion_weight_;  // zero for the axes a grid lacks
    std::fill(y, y + unknowns(), 0.0);
    // Rows j .. j + rows of the layer's vertex planes, as one loop where their storage is
    // contiguous (R == nvx and no wrap in y), else row by row.
    const auto row_blocks = [&](auto&& block) {
      if (!padded) {
        const std::size_t straight =
            d >= 2 && nvy == ny ? ny - 1 : ny;  // periodic y: the last row wraps
        if (straight > 0) block(std::size_t{0}, straight);
        if (straight < ny) block(straight, std::size_t{1});
      } else {
        for (std::size_t j = 0; j < ny; ++j) block(j, std::size_t{1});
      }
    };
    for (std::size_t k = 0; k < nz; ++k) {
      const std::size_t k1 = d >= 3 ? (k + 1) % nvz : k;
      const double* const xk = x + k * nvy * nvx;
      const double* const xk1 = x + k1 * nvy * nvx;
      // Sums and differences across y and z, per vertex.
      row_blocks([&](std::size_t j, std::size_t rows) {
        const std::size_t j1 = d >= 2 ? (j + 1) % nvy : j;
        const double* x00 = xk + j * nvx;
        const double* x10 = xk + j1 * nvx;
        const double* x01 = xk1 + j * nvx;
        const double* x11 = xk1 + j1 * nvx;
        const std::size_t n = padded ? nvx : rows * nvx, at = j * R;
        if (d == 3) {
#pragma omp simd
          for (std::size_t q = 0; q < n; ++q) {
            ss[at + q] = (x00[q] + x10[q]) + (x01[q] + x11[q]);
            ds[at + q] = (x10[q] - x00[q]) + (x11[q] - x01[q]);
            sd[at + q] = (x01[q] - x00[q]) + (x11[q] - x10[q]);
          }
        } else if (d == 2) {
#pragma omp simd
          for (std::size_t q = 0; q < n; ++q) {
            ss[at + q] = x00[q] + x10[q];
            ds[at + q] = x10[q] - x00[q];
          }
        } else {
          std::copy_n(x00, n, ss + at);
        }
        if (padded) ss[at + nx] = ss[at], ds[at + nx] = ds[at], sd[at + nx] = sd[at];
      });
      // Per cell (the padding column's weights are zero): weighted u, g_x, g_y, g_z.
      const double* sigma = removal_by_row_.data() + (bin * nz + k) * layer;
      const double* D = diffusion_by_row_.data() + (bin * nz + k) * layer;
#pragma omp simd
      for (std::size_t q = 0; q < layer; ++q) {
        w0[q + 1] = sigma[q] * (ss[q] + ss[q + 1]);
        wx[q + 1] = ca[0] * D[q] * (ss[q + 1] - ss[q]);
        wy[q + 1] = ca[1] * D[q] * (ds[q] + ds[q + 1]);
        wz[q + 1] = ca[2] * D[q] * (sd[q] + sd[q + 1]);
      }
      // Transposes along x: vertex q takes cell q as its -x corner and cell q - 1 as its
      // +x corner (at a row's start, the zero of the row before).
#pragma omp simd
      for (std::size_t q = 0; q < layer; ++q) {
        ss[q] = (w0[q + 1] + w0[q]) + (wx[q] - wx[q + 1]);
        ds[q] = wy[q + 1] + wy[q];
        sd[q] = wz[q + 1] + wz[q];
      }
      // ... and across y and z, into the two planes, one target row block at a time (on
      // a periodic axis of one cell two of the targets are the same row).
      double* const yk = y + k * nvy * nvx;
      double* const yk1 = y + k1 * nvy * nvx;
      row_blocks([&](std::size_t j, std::size_t rows) {
        const std::size_t j1 = d >= 2 ? (j + 1) % nvy : j;
        const std::size_t n = padded ? nvx : rows * nvx, at = j * R;
        const auto add = [&](double* target, double sy, double sz) {
#pragma omp simd
          for (std::size_t q = 0; q < n; ++q)
            target[q] += ss[at + q] + sy * ds[at + q] + sz * sd[at + q];
          if (padded) target[0] += ss[at + nx] + sy * ds[at + nx] + sz * sd[at + nx];
        };
        add(yk + j * nvx, -1.0, -1.0);
        if (d >= 2) add(yk + j1 * nvx, 1.0, -1.0);
        if (d >= 3) {
          add(yk1 + j * nvx, -1.0, 1.0);
          add(yk1 + j1 * nvx, 1.0, 1.0);
        }
      });
    }
    for (const VacuumFace& face : vacuum_faces_) {  // (area / 2) e_face^2
      double sum = 0.0;
      for (int q = 0; q < face_corners_; ++q) sum += x[face.vertex[q]];
      for (int q = 0; q < face_corners_; ++q) y[face.vertex[q]] += face.weight * sum;
    }
  }

  bool on_vertices() const override { return true; }
  void restrict_rhs(const double* cell_rhs, double* rhs) const override {
    const std::size_t cs = static_cast<std::size_t>(corners_);
    std::fill(rhs, rhs + unknowns(), 0.0);
    for (std::size_t c = 0; c < cells_; ++c)
      for (std::size_t q = 0; q < cs; ++q) rhs[corner_[c * cs + q]] += cell_rhs[c] / corners_;
  }
  void prolong(const double* solution, double* cell_e) const override {
    const std::size_t cs = static_cast<std::size_t>(corners_);
    for (std::size_t c = 0; c < cells_; ++c) {
      double sum = 0.0;
      for (std::size_t q = 0; q < cs; ++q) sum += solution[corner_[c * cs + q]];
      cell_e[c] = sum / corners_;
    }
  }

 protected:
  void diagonal(std::size_t bin, double* d) const override {
    // Corner coefficients merged first: on a periodic axis of one cell both corners
    // are the same vertex.
    const std::size_t cs = static_cast<std::size_t>(corners_);
    const double volume = grid_.cell_volume();
    std::fill(d, d + unknowns(), 0.0);
    for (const VacuumFace& face : vacuum_faces_)
      for (int q = 0; q < face_corners_; ++q) d[face.vertex[q]] += face.weight;
    for (std::size_t c = 0; c < cells_; ++c) {
      const std::size_t* v = corner_.data() + c * cs;
      for (std::size_t q = 0; q < cs; ++q) {
        bool first = true;
        for (std::size_t p = 0; p < q; ++p) first = first && v[p] != v[q];
        if (!first) continue;
        double p_coefficient = 0.0, g_coefficient[3] = {0.0, 0.0, 0.0};
        for (std::size_t p = q; p < cs; ++p) {
          if (v[p] != v[q]) continue;
          p_coefficient += 1.0 / corners_;
          for (int a = 0; a < dimension_; ++a)
            g_coefficient[a] += ((p >> a) & 1 ? 2.0 : -2.0) / corners_ / grid_.spacing(a);
        }
        double sum = removal_[bin * cells_ + c] * p_coefficient * p_coefficient;
        for (int a = 0; a < dimension_; ++a)
          sum += diffusion_[bin * cells_ + c] * g_coefficient[a] * g_coefficient[a];
        d[v[q]] += volume * sum;
      }
    }
  }

 private:
  std::size_t vertex(std::size_t i, std::size_t j, std::size_t k) const {
    return (k * vertices_[1] + j) * vertices_[0] + i;
  }

  int dimension_, corners_;
  std::array<std::size_t, 3> vertices_{};
  std::vector<std::size_t> corner_;  // [cell][corner], corner bit a = + side along axis a
  struct VacuumFace {
    double weight;                      // (area / 2) / corners^2
    std::array<std::size_t, 4> vertex;  // the face's corners (face_corners_ of them)
  };
  int face_corners_;
  std::vector<VacuumFace> vacuum_faces_;
  // apply's layout: rows of row_ values (the vertices of a row, plus a copy of vertex 0
  // on a periodic x), the cell weights sigma V / 4^d and D per [bin][layer][row][row_]
  // (zero in the padding column), and 4 V / (4^d h_a^2) per axis.
  std::size_t row_ = 0;
  std::vector<double> removal_by_row_, diffusion_by_row_;
  double diffusion_weight_[3] = {0.0, 0.0, 0.0};
};

}  // namespace

std::unique_ptr<DiffusionOperator> make_vertex_diffusion(
    const mesh::StructuredGrid& grid, DiffusionCoefficients coefficients,
    const std::array<BoundarySpec, 6>& boundaries) {
  return std::make_unique<VertexDiffusion>(grid, std::move(coefficients), boundaries);
}

}  // namespace ordinate
