// The two DSA diffusion forms (solver/core/diffusion.hpp) as operators: on a periodic
// grid each Fourier mode is an eigenvector with exactly the symbol that the Fourier
// analysis of tests/stability/dsa_test.cpp assumes; with vacuum, reflective and periodic
// faces and varying coefficients the operator is symmetric and equals the quadratic form
// its header states (evaluated here independently, corner by corner).
#include "solver/core/diffusion.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

using namespace ordinate;

namespace {

constexpr double kPi = std::numbers::pi;

MaterialFields media(const mesh::StructuredGrid& grid, bool varying) {
  MaterialFields m;
  m.cells = grid.cell_count();
  m.bins = 1;
  m.sigma_a.resize(m.cells);
  m.sigma_s.resize(m.cells);
  m.source.assign(m.cells, 0.0);
  m.hg_g.assign(m.cells, 0.0);
  for (std::size_t c = 0; c < m.cells; ++c) {
    m.sigma_a[c] = varying ? 0.1 + 0.05 * static_cast<double>(c % 7) : 0.3;
    m.sigma_s[c] = varying ? 2.0 + static_cast<double>(c % 5) : 1.7;
  }
  return m;
}

std::array<BoundarySpec, 6> faces(FaceKind x, FaceKind y, FaceKind z) {
  std::array<BoundarySpec, 6> b;
  b[0].kind = b[1].kind = x;
  b[2].kind = b[3].kind = y;
  b[4].kind = b[5].kind = z;
  return b;
}

TEST(Diffusion, FourierModesAreEigenvectorsWithTheAnalysedSymbols) {
  const mesh::StructuredGrid grid(3, {8, 6, 4}, {0, 0, 0}, {2.0, 0.9, 2.4});
  const MaterialFields m = media(grid, false);
  const auto periodic = faces(FaceKind::periodic, FaceKind::periodic, FaceKind::periodic);
  const double sigma = 0.3, D = 1.0 / (3.0 * 2.0), V = grid.cell_volume();
  const int modes[][3] = {{1, 0, 0}, {0, 2, 1}, {3, 1, 2}, {4, 3, 2}, {2, 3, 0}};
  for (SpatialScheme scheme : {SpatialScheme::diamond, SpatialScheme::step}) {
    const auto A = DiffusionOperator::make(scheme, grid, m, periodic);
    ASSERT_EQ(A->unknowns(), grid.cell_count());  // periodic: as many vertices as cells
    for (const auto& mode : modes) {
      double t[3], symbol;
      for (int a = 0; a < 3; ++a) t[a] = 2.0 * kPi * mode[a] / static_cast<double>(grid.cells(a));
      if (scheme == SpatialScheme::diamond) {
        double c2[3];
        for (int a = 0; a < 3; ++a) c2[a] = std::pow(std::cos(t[a] / 2.0), 2);
        symbol = sigma * c2[0] * c2[1] * c2[2];
        for (int a = 0; a < 3; ++a)
          symbol += D * 4.0 / std::pow(grid.spacing(a), 2) * std::pow(std::sin(t[a] / 2.0), 2) *
                    c2[(a + 1) % 3] * c2[(a + 2) % 3];
        symbol *= V;
      } else {
        symbol = V * sigma;
        for (int a = 0; a < 3; ++a)
          symbol += grid.face_area(a) / 4.0 * (2.0 - 2.0 * std::cos(t[a])) +
                    V * D * std::pow(std::sin(t[a]), 2) / std::pow(grid.spacing(a), 2);
      }
      std::vector<double> x(grid.cell_count()), y(x.size());
      for (std::size_t k = 0; k < grid.cells(2); ++k)
        for (std::size_t j = 0; j < grid.cells(1); ++j)
          for (std::size_t i = 0; i < grid.cells(0); ++i)
            x[grid.index(i, j, k)] =
                std::cos(t[0] * static_cast<double>(i) + t[1] * static_cast<double>(j) +
                         t[2] * static_cast<double>(k) + 0.3);
      A->apply(0, x.data(), y.data());
      for (std::size_t v = 0; v < x.size(); ++v)
        ASSERT_NEAR(y[v], symbol * x[v], 1e-12 * symbol + 1e-14)
            << (scheme == SpatialScheme::diamond ? "vertex" : "upwind") << " mode " << mode[0]
            << mode[1] << mode[2];
    }
  }
}

// x^T A x of the vertex form from its definition, one cell at a time.
double vertex_energy(const mesh::StructuredGrid& grid, const MaterialFields& m,
                     const std::array<BoundarySpec, 6>& b, const std::vector<double>& x) {
  const int d = grid.dimension(), corners = 1 << d;
  std::size_t nv[3] = {1, 1, 1};
  for (int a = 0; a < d; ++a) nv[a] = grid.cells(a) + (b[2 * a].kind == FaceKind::periodic ? 0 : 1);
  double energy = 0.0;
  for (std::size_t k = 0; k < grid.cells(2); ++k)
    for (std::size_t j = 0; j < grid.cells(1); ++j)
      for (std::size_t i = 0; i < grid.cells(0); ++i) {
        const std::size_t c = grid.index(i, j, k), ijk[3] = {i, j, k};
        double value[8];
        for (int q = 0; q < corners; ++q) {
          std::size_t v[3] = {0, 0, 0};
          for (int a = 0; a < d; ++a) v[a] = (ijk[a] + ((q >> a) & 1)) % nv[a];
          value[q] = x[(v[2] * nv[1] + v[1]) * nv[0] + v[0]];
        }
        double mean = 0.0;
        for (int q = 0; q < corners; ++q) mean += value[q] / corners;
        const double D = 1.0 / (3.0 * (m.sigma_a[c] + m.sigma_s[c]));
        double cell = m.sigma_a[c] * mean * mean;
        for (int a = 0; a < d; ++a) {
          double face[2] = {0.0, 0.0};
          for (int q = 0; q < corners; ++q) face[(q >> a) & 1] += value[q] / (corners / 2);
          cell += D * std::pow((face[1] - face[0]) / grid.spacing(a), 2);
          for (int side = 0; side < 2; ++side) {  // Marshak on vacuum faces
            const bool edge = side ? ijk[a] + 1 == grid.cells(a) : ijk[a] == 0;
            if (edge && b[2 * a + side].kind == FaceKind::vacuum)
              energy += 0.5 * grid.face_area(a) * face[side] * face[side];
          }
        }
        energy += grid.cell_volume() * cell;
      }
  return energy;
}

TEST(Diffusion, SymmetricAndEqualToItsQuadraticFormWithEveryFaceKind) {
  std::mt19937 random(7);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  const mesh::StructuredGrid grids[] = {
      mesh::StructuredGrid(1, {9, 1, 1}, {0, 0, 0}, {3, 1, 1}),
      mesh::StructuredGrid(2, {5, 7, 1}, {0, 0, 0}, {1, 2, 1}),
      mesh::StructuredGrid(3, {4, 3, 5}, {0, 0, 0}, {1, 1.5, 0.5})};
  auto b = faces(FaceKind::vacuum, FaceKind::periodic, FaceKind::vacuum);
  b[1].kind = FaceKind::reflective;  // xmax
  b[5].kind = FaceKind::reflective;  // zmax
  for (const auto& grid : grids) {
    const MaterialFields m = media(grid, true);
    for (SpatialScheme scheme : {SpatialScheme::diamond, SpatialScheme::step}) {
      const auto A = DiffusionOperator::make(scheme, grid, m, b);
      std::vector<double> x(A->unknowns()), z(x.size()), Ax(x.size()), Az(x.size());
      for (std::size_t v = 0; v < x.size(); ++v) {
        x[v] = uniform(random);
        z[v] = uniform(random);
      }
      A->apply(0, x.data(), Ax.data());
      A->apply(0, z.data(), Az.data());
      double zAx = 0.0, xAz = 0.0, xAx = 0.0;
      for (std::size_t v = 0; v < x.size(); ++v) {
        zAx += z[v] * Ax[v];
        xAz += x[v] * Az[v];
        xAx += x[v] * Ax[v];
      }
      EXPECT_NEAR(zAx, xAz, 1e-12 * std::abs(xAx)) << grid.dimension() << "D";
      EXPECT_GT(xAx, 0.0);
      if (scheme == SpatialScheme::diamond) {
        EXPECT_NEAR(xAx, vertex_energy(grid, m, b, x), 1e-12 * xAx) << grid.dimension() << "D";
      }
    }
  }
}

TEST(Diffusion, SolveReturnsTheCorrectionThatSatisfiesTheSystem) {
  // The step form's unknowns are the cells, so its correction satisfies A e = r: the 1D
  // banded direct solve (band read off by probing) and the 3D conjugate gradients.
  for (int dim : {1, 3}) {
    const mesh::StructuredGrid grid(
        dim, {dim == 1 ? 50u : 6u, dim == 1 ? 1u : 5u, dim == 1 ? 1u : 4u}, {0, 0, 0}, {5, 1, 1});
    const MaterialFields m = media(grid, true);
    const auto b = faces(FaceKind::vacuum, FaceKind::vacuum, FaceKind::vacuum);
    const auto A = DiffusionOperator::make(SpatialScheme::step, grid, m, b);
    std::vector<double> r(grid.cell_count()), e(r.size()), Ae(r.size());
    for (std::size_t c = 0; c < r.size(); ++c) r[c] = std::sin(0.7 * static_cast<double>(c)) + 1.2;
    A->solve(r.data(), e.data(), 1e-12);
    A->apply(0, e.data(), Ae.data());
    for (std::size_t c = 0; c < r.size(); ++c)
      ASSERT_NEAR(Ae[c], r[c], 1e-9) << dim << "D cell " << c;
  }
}

}  // namespace
