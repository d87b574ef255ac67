// The DSA diffusion form consistent with diamond differencing (see diffusion.hpp):
//   A = sum over cells V [ sigma_a (P e)^2 + D sum_a (G_a e)^2 ] + sum over vacuum faces
//       (area / 2) e_face^2   (as a quadratic form; Marshak: net current e / 2 out),
// e on the cell vertices, P e the mean of a cell's 2^d corners, G_a e the mean over its
// + face minus the mean over its - face, divided by h_a. The right-hand side is
// restricted by P^T and the correction prolonged by P, so its Fourier symbol is
// sigma_a + sum_a (4D/h^2) tan^2(t_a/2), the P1 limit of diamond (Alcouffe's
// edge-centred diffusion in 1D).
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
            corner_[c * static_cast<std::size_t>(corners_) + static_cast<std::size_t>(q)] = vertex(v[0], v[1], v[2]);
          }
        }
    // Marshak on vacuum-type faces, e_face the mean of the face's corners (a lumped
    // face term lets the boundary's hourglass modes through: rate 0.37 instead of 0.15
    // on a 2D box of cells 10 mean free paths thick).
    for (int f = 0; f < 2 * dimension_; ++f) {
      const int a = f / 2;
      if (periodic(a) || reflective(f)) continue;
      for (std::size_t c = 0; c < cells_; ++c) {
        const std::size_t i = c % n[0], j = (c / n[0]) % n[1], k = c / (n[0] * n[1]), ijk[3] = {i, j, k};
        if (ijk[a] != (f % 2 ? n[a] - 1 : 0)) continue;
        VacuumFace face{0.5 * grid.face_area(a) / (face_corners_ * face_corners_), {}};
        int q_face = 0;
        for (int q = 0; q < corners_; ++q)
          if (((q >> a) & 1) == f % 2)
            face.vertex[q_face++] = corner_[c * static_cast<std::size_t>(corners_) + static_cast<std::size_t>(q)];
        vacuum_faces_.push_back(face);
      }
    }
    finish(vertices_[0] * vertices_[1] * vertices_[2], 1);
  }

  void apply(std::size_t bin, const double* x, double* y) const override {
    // A = P^T (sigma V) P + sum_a G_a^T (D V) G_a, with P = S_z S_y S_x / 2^d and
    // G_a = D_a prod_{b != a} S_b / (2^(d-1) h_a), where S_b sums and D_b differences the
    // two vertices of each cell along axis b. Applied as passes along one axis at a time
    // over whole rows (they vectorize; a gather of 8 corners per cell does not), sharing
    // the partial products: x -> {S, D}_x -> {SS, SD, DS} -> {SSS, SSD, SDS, DSS}, then
    // the transposes in reverse order.
    thread_local std::vector<double> scratch;
    const std::size_t nv = unknowns();
    const int d = dimension_;
    // Every intermediate field has at most one value per vertex.
    scratch.resize(nv * 2 * static_cast<std::size_t>(d + 1));
    double* buffers[2][4];
    for (int t = 0; t < 2; ++t)
      for (int f = 0; f <= d; ++f) buffers[t][f] = scratch.data() + static_cast<std::size_t>(t * (d + 1) + f) * nv;
    // Forward: field f of stage a+1 is field f of stage a summed along a, plus (new) the
    // sum field of stage a differenced along a, stored as field a + 1.
    std::array<std::size_t, 3> in_shape = vertices_;
    const double* fields[4] = {x, nullptr, nullptr, nullptr};
    for (int a = 0; a < d; ++a) {
      double** out = buffers[a % 2];
      std::array<std::size_t, 3> out_shape = in_shape;
      out_shape[a] = grid_.cells(a);
      for (int f = 0; f <= a; ++f) pair_pass(fields[f], in_shape, a, out[f], false);
      pair_pass(fields[0], in_shape, a, out[a + 1], true);
      for (int f = 0; f <= a + 1; ++f) fields[f] = out[f];
      in_shape = out_shape;
    }
    // Cell weights: field 0 -> sigma V / 4^d, field a+1 -> D V / (4^(d-1) h_a^2).
    const double volume = grid_.cell_volume(), corners2 = static_cast<double>(corners_) * corners_;
    const double* sigma = removal_.data() + bin * cells_;
    const double* D = diffusion_.data() + bin * cells_;
    double* weighted[4];
    for (int f = 0; f <= d; ++f) weighted[f] = buffers[d % 2][f];
    {
      const double w0 = volume / corners2;
      const double* in = fields[0];
#pragma omp simd
      for (std::size_t c = 0; c < cells_; ++c) weighted[0][c] = w0 * sigma[c] * in[c];
    }
    for (int a = 0; a < d; ++a) {
      const double h = grid_.spacing(a), wa = 4.0 * volume / (corners2 * h * h);
      const double* in = fields[a + 1];
#pragma omp simd
      for (std::size_t c = 0; c < cells_; ++c) weighted[a + 1][c] = wa * D[c] * in[c];
    }
    // Transposes, z (or the last axis) first: field 0 gathers S_a^T of field 0 and D_a^T
    // of field a + 1; the other fields take S_a^T.
    const double* back[4];
    for (int f = 0; f <= d; ++f) back[f] = weighted[f];
    std::array<std::size_t, 3> cell_shape = in_shape;
    for (int a = d - 1; a >= 0; --a) {
      std::array<std::size_t, 3> out_shape = cell_shape;
      out_shape[a] = vertices_[a];
      double** out = a == 0 ? nullptr : buffers[a % 2];
      double* target0 = a == 0 ? y : out[0];
      pair_transpose(back[0], cell_shape, a, target0, false, false);
      pair_transpose(back[a + 1], cell_shape, a, target0, true, true);
      for (int f = 1; f <= a; ++f) pair_transpose(back[f], cell_shape, a, out[f], false, false);
      back[0] = target0;
      for (int f = 1; f <= a; ++f) back[f] = out[f];
      cell_shape = out_shape;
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
        for (int a = 0; a < dimension_; ++a) sum += diffusion_[bin * cells_ + c] * g_coefficient[a] * g_coefficient[a];
        d[v[q]] += volume * sum;
      }
    }
  }

 private:
  /// out = S_a in (difference: D_a in): along axis a, the pair (v, v+1) of vertices of
  /// each cell, v + 1 wrapping on a periodic axis. `shape` is in's extent per axis.
  void pair_pass(const double* in, const std::array<std::size_t, 3>& shape, int a, double* out, bool difference) const {
    const std::size_t cells_a = grid_.cells(a), stride = a == 0 ? 1 : a == 1 ? shape[0] : shape[0] * shape[1];
    const std::size_t outer = a == 2 ? 1 : a == 1 ? shape[2] : shape[1] * shape[2];
    const bool wraps = cells_a == shape[a];  // periodic: the last cell pairs with vertex 0
    const std::size_t straight = (wraps ? cells_a - 1 : cells_a) * stride;
    const double sign = difference ? 1.0 : -1.0;  // out = in[v + 1] - sign in[v]
    for (std::size_t o = 0; o < outer; ++o) {
      const double* src = in + o * stride * shape[a];
      double* dst = out + o * stride * cells_a;
#pragma omp simd
      for (std::size_t q = 0; q < straight; ++q) dst[q] = src[q + stride] - sign * src[q];
      if (wraps)
        for (std::size_t q = 0; q < stride; ++q) dst[straight + q] = src[q] - sign * src[straight + q];
    }
  }
  /// out (+)= S_a^T g (difference: D_a^T g): vertex v takes the cells v - 1 and v.
  void pair_transpose(const double* g, const std::array<std::size_t, 3>& shape, int a, double* out, bool difference,
                      bool accumulate) const {
    const std::size_t cells_a = grid_.cells(a), verts = vertices_[a];
    const std::size_t stride = a == 0 ? 1 : a == 1 ? shape[0] : shape[0] * shape[1];
    const std::size_t outer = a == 2 ? 1 : a == 1 ? shape[2] : shape[1] * shape[2];
    const bool wraps = cells_a == verts;
    const double sign = difference ? -1.0 : 1.0;  // D^T: g[v - 1] - g[v]
    for (std::size_t o = 0; o < outer; ++o) {
      const double* src = g + o * stride * cells_a;
      double* dst = out + o * stride * verts;
      // Vertex layer v < cells_a takes sign g[v]; layer v >= 1 takes g[v - 1]; on a
      // periodic axis layer 0 takes the last cell instead of nothing.
      const std::size_t span = cells_a * stride;
      if (accumulate) {
#pragma omp simd
        for (std::size_t q = 0; q < span; ++q) dst[q] += sign * src[q];
      } else {
#pragma omp simd
        for (std::size_t q = 0; q < span; ++q) dst[q] = sign * src[q];
        if (!wraps) std::fill(dst + span, dst + span + stride, 0.0);
      }
#pragma omp simd
      for (std::size_t q = stride; q < verts * stride; ++q) dst[q] += src[q - stride];
      if (wraps)
        for (std::size_t q = 0; q < stride; ++q) dst[q] += src[span - stride + q];
    }
  }

  std::size_t vertex(std::size_t i, std::size_t j, std::size_t k) const {
    return (k * vertices_[1] + j) * vertices_[0] + i;
  }

  int dimension_, corners_;
  std::array<std::size_t, 3> vertices_{};
  std::vector<std::size_t> corner_;  // [cell][corner], corner bit a = + side along axis a
  struct VacuumFace {
    double weight;                     // (area / 2) / corners^2
    std::array<std::size_t, 4> vertex;  // the face's corners (face_corners_ of them)
  };
  int face_corners_;
  std::vector<VacuumFace> vacuum_faces_;
};

}  // namespace

std::unique_ptr<DiffusionOperator> make_vertex_diffusion(const mesh::StructuredGrid& grid, DiffusionCoefficients coefficients,
                                                         const std::array<BoundarySpec, 6>& boundaries) {
  return std::make_unique<VertexDiffusion>(grid, std::move(coefficients), boundaries);
}

}  // namespace ordinate
