// The DSA diffusion form consistent with step (upwind) differencing (see diffusion.hpp).
// Taking the P1 moments of the upwind equations, a face passes the partial currents
// phi/4 + J/2 downwind, so the balance holds
//   sum_a [ (area/4)(2 e_i - e_i-1 - e_i+1) + V (J_i+1 - J_i-1) / (2 h) ] + V sigma_a e_i,
// with J_i = -D (e_i+1 - e_i-1) / (2 h) along each axis (the J-diffusion of the first
// moment dropped: it matters only for cells thinner than the wavelength it damps).
// As a quadratic form: A = sum over faces (area/4)(jump of e)^2 + sum over cells
// V [ sigma_a e^2 + D sum_a (G_a e)^2 ] with the centred gradient G_a; vacuum faces have
// a zero ghost (the upwind inflow of the error is zero), reflective faces a mirrored one.
#include <array>
#include <utility>

#include "solver/core/diffusion.hpp"

namespace ordinate {
namespace {

constexpr std::size_t kNone = static_cast<std::size_t>(-1);

class UpwindDiffusion final : public DiffusionOperator {
 public:
  UpwindDiffusion(const mesh::StructuredGrid& grid, DiffusionCoefficients coefficients,
                  const std::array<BoundarySpec, 6>& boundaries)
      : DiffusionOperator(grid, std::move(coefficients), boundaries), dimension_(grid.dimension()) {
    // The cell (or mirror, or nothing) on each side of every cell along each axis.
    const auto n = grid.cell_counts();
    boundary_.assign(cells_, 0.0);
    for (int a = 0; a < dimension_; ++a) {
      for (int side = 0; side < 2; ++side) neighbour_[a][side].resize(cells_);
      const std::size_t stride = a == 0   ? 1
                                 : a == 1 ? n[0]
                                          : n[0] * n[1],
                        count = n[static_cast<std::size_t>(a)];
      for (std::size_t c = 0; c < cells_; ++c) {
        const std::size_t at = (c / stride) % count;
        for (int side = 0; side < 2; ++side) {
          const bool edge = side ? at + 1 == count : at == 0;
          std::size_t other = side ? c + stride : c - stride;
          const bool vacuum = edge && !periodic(a) && !reflective(2 * a + side);
          if (edge)
            other = periodic(a) ? (side ? c - (count - 1) * stride : c + (count - 1) * stride)
                    : reflective(2 * a + side) ? c
                                               : kNone;
          neighbour_[a][side][c] = other;
          if (vacuum) boundary_[c] += grid.face_area(a) / 4.0;
        }
      }
      // D in J = -D G e. Beside a vacuum face the current's own upwind exchange, dropped
      // inside, is not small: the ghost current there is zero, so the first moment of the
      // boundary cell holds (3/8)(2 J_0 - J_1) ~ (3/8) J_0 per h besides sigma J_0, and
      // D = 1 / (3 sigma + 9 / (8 h)). Without it thin boundary cells act as a Dirichlet
      // condition and the rate of SI + DSA rises from 0.21 to 0.52 at sigma h = 0.01 (1D).
      current_[a] = diffusion_;
      for (std::size_t c = 0; c < cells_; ++c)
        if (neighbour_[a][0][c] == kNone || neighbour_[a][1][c] == kNone)
          for (std::size_t g = 0; g < bins_; ++g) {
            double& D = current_[a][g * cells_ + c];
            D = 1.0 / (1.0 / D + 9.0 / (8.0 * grid.spacing(a)));
          }
    }
    finish(cells_, 2);
  }

  void apply(std::size_t bin, const double* x, double* y) const override {
    const double volume = grid_.cell_volume();
    const double* sigma = removal_.data() + bin * cells_;
    for (std::size_t c = 0; c < cells_; ++c) y[c] = (volume * sigma[c] + boundary_[c]) * x[c];
    for (int a = 0; a < dimension_; ++a) {
      const double partial = grid_.face_area(a) / 4.0, half_inverse_h = 0.5 / grid_.spacing(a);
      const std::size_t *minus = neighbour_[a][0].data(), *plus = neighbour_[a][1].data();
      const double* D = current_[a].data() + bin * cells_;
      // Partial currents: each face once, from the cell on its - side (a vacuum face on
      // the - side of the domain from its cell).
      for (std::size_t c = 0; c < cells_; ++c) {
        const std::size_t p = plus[c];
        if (p != kNone && p != c) {
          const double t = partial * (x[c] - x[p]);
          y[c] += t;
          y[p] -= t;
        }
      }
      // G^T D G.
      for (std::size_t c = 0; c < cells_; ++c) {
        const std::size_t p = plus[c], m = minus[c];
        if (p == m) continue;
        const double xp = p == kNone ? 0.0 : x[p], xm = m == kNone ? 0.0 : x[m];
        const double g = volume * D[c] * (xp - xm) * half_inverse_h * half_inverse_h;
        if (p != kNone) y[p] += g;
        if (m != kNone) y[m] -= g;
      }
    }
  }

  bool on_vertices() const override { return false; }
  void restrict_rhs(const double* cell_rhs, double* rhs) const override {
    std::copy(cell_rhs, cell_rhs + cells_, rhs);
  }
  void prolong(const double* solution, double* cell_e) const override {
    std::copy(solution, solution + cells_, cell_e);
  }

 protected:
  void diagonal(std::size_t bin, double* d) const override {
    const double volume = grid_.cell_volume();
    for (std::size_t c = 0; c < cells_; ++c)
      d[c] = volume * removal_[bin * cells_ + c] + boundary_[c];
    for (int a = 0; a < dimension_; ++a) {
      const double partial = grid_.face_area(a) / 4.0,
                   h2 = 4.0 * grid_.spacing(a) * grid_.spacing(a);
      for (std::size_t c = 0; c < cells_; ++c) {
        const std::size_t p = neighbour_[a][1][c], m = neighbour_[a][0][c];
        if (p != kNone && p != c) {
          d[c] += partial;
          d[p] += partial;
        }
        if (p == m) continue;
        const double w = volume * current_[a][bin * cells_ + c] / h2;
        if (p != kNone) d[p] += w;
        if (m != kNone) d[m] += w;
      }
    }
  }

 private:
  int dimension_;
  std::vector<double> boundary_;                // [cell] partial currents out through vacuum faces
  std::array<std::vector<double>, 3> current_;  // [axis][bin][cell] D of the current along the axis
  std::array<std::array<std::vector<std::size_t>, 2>, 3> neighbour_;  // [axis][side][cell]
};

}  // namespace

std::unique_ptr<DiffusionOperator> make_upwind_diffusion(
    const mesh::StructuredGrid& grid, DiffusionCoefficients coefficients,
    const std::array<BoundarySpec, 6>& boundaries) {
  return std::make_unique<UpwindDiffusion>(grid, std::move(coefficients), boundaries);
}

}  // namespace ordinate
