// solver/linear: GMRES over a shell operator and the graph Poisson solve, both on PETSc,
// against systems whose solutions are known.
#include <gtest/gtest.h>
#include <petscvec.h>

#include <cmath>
#include <cstdint>
#include <random>

#include "solver/linear/graph_poisson.hpp"
#include "solver/linear/krylov.hpp"
#include "solver/linear/memory.hpp"
#include "solver/linear/petsc_runtime.hpp"

namespace ordinate {
namespace {

// (I - A) x with A x = 0.45 (x_{i-1} + x_{i+1}) + 0.05 x_{i+2}: nonsymmetric, ||A|| < 1.
constexpr std::size_t kN = 200;
void apply(const double* x, double* y) {
  for (std::size_t i = 0; i < kN; ++i) {
    double a = 0.0;
    if (i > 0) a += 0.45 * x[i - 1];
    if (i + 1 < kN) a += 0.45 * x[i + 1];
    if (i + 2 < kN) a += 0.05 * x[i + 2];
    y[i] = x[i] - a;
  }
}

std::vector<double> known_solution() {
  std::vector<double> x(kN);
  for (std::size_t i = 0; i < kN; ++i)
    x[i] = std::sin(0.1 * static_cast<double>(i)) + 0.01 * static_cast<double>(i);
  return x;
}

TEST(Gmres, SolvesANonsymmetricSystemToItsToleranceWithRestarts) {
  const std::vector<double> exact = known_solution();
  std::vector<double> b(kN), x(kN, 0.0);
  apply(exact.data(), b.data());
  int reports = 0;
  const GmresResult r = gmres(apply, {}, b, x, 1e-10, 1000, 10, [&](const GmresReport& rep) {
    EXPECT_EQ(rep.iteration, ++reports);
    return true;
  });
  EXPECT_TRUE(r.converged);
  EXPECT_GT(r.iterations, 10);  // more than one restart cycle
  EXPECT_EQ(static_cast<int>(r.residual_history.size()), r.iterations);
  EXPECT_EQ(reports, r.iterations);
  EXPECT_LE(r.residual_history.back(), 1e-10);
  // The true residual meets the tolerance (not only GMRES's recurrence for it).
  std::vector<double> ax(kN);
  apply(x.data(), ax.data());
  double res = 0.0, bn = 0.0;
  for (std::size_t i = 0; i < kN; ++i) res += (b[i] - ax[i]) * (b[i] - ax[i]), bn += b[i] * b[i];
  EXPECT_LE(std::sqrt(res / bn), 2e-10);
  for (std::size_t i = 0; i < kN; ++i) EXPECT_NEAR(x[i], exact[i], 1e-7);
}

TEST(Gmres, AnExactPreconditionerConvergesInOneIteration) {
  // P^-1 = (I - A)^-1 applied by an inner GMRES: the flexible outer one needs one step.
  const std::vector<double> exact = known_solution();
  std::vector<double> b(kN), x(kN, 0.0);
  apply(exact.data(), b.data());
  const VectorMap inverse = [](const double* in, double* out) {
    std::vector<double> rhs(in, in + kN), y(kN, 0.0);
    gmres(apply, {}, rhs, y, 1e-13, 1000, 200);
    std::copy(y.begin(), y.end(), out);
  };
  const GmresResult r = gmres(apply, inverse, b, x, 1e-9, 100, 30);
  EXPECT_TRUE(r.converged);
  EXPECT_EQ(r.iterations, 1);
  for (std::size_t i = 0; i < kN; ++i) EXPECT_NEAR(x[i], exact[i], 1e-9);
}

TEST(Gmres, TheObserverStopsTheSolveWithTheIterateSoFar) {
  const std::vector<double> exact = known_solution();
  std::vector<double> b(kN), x(kN, 0.0);
  apply(exact.data(), b.data());
  const GmresResult r = gmres(apply, {}, b, x, 1e-12, 1000, 30,
                              [](const GmresReport& rep) { return rep.iteration < 5; });
  EXPECT_FALSE(r.converged);
  EXPECT_EQ(r.iterations, 5);
  double change = 0.0;
  for (double v : x) change += std::abs(v);
  EXPECT_GT(change, 0.0);  // x moved from the zero start
}

TEST(Gmres, AZeroRightHandSideGivesZeroAndAnIterationCapIsNotConvergence) {
  std::vector<double> b(kN, 0.0), x(kN, 1.0);
  EXPECT_TRUE(gmres(apply, {}, b, x, 1e-8, 10, 5).converged);
  for (double v : x) EXPECT_EQ(v, 0.0);
  const std::vector<double> exact = known_solution();
  apply(exact.data(), b.data());
  const GmresResult capped = gmres(apply, {}, b, x, 1e-14, 3, 30);
  EXPECT_FALSE(capped.converged);
  EXPECT_EQ(capped.iterations, 3);
}

TEST(Gmres, AZeroStartCostsNoResidualProduct) {
  // Each product of the operator is a transport sweep: from x = 0 the first residual is
  // b itself, so a solve of n iterations applies it n times; from any other start n + 1.
  const std::vector<double> exact = known_solution();
  std::vector<double> b(kN);
  apply(exact.data(), b.data());
  int products = 0;
  const VectorMap counted = [&](const double* in, double* out) {
    ++products;
    apply(in, out);
  };
  std::vector<double> cold(kN, 0.0), warm(kN, 0.0);
  warm[7] = 1e-3;
  const GmresResult from_zero = gmres(counted, {}, b, cold, 1e-10, 1000, 200);
  EXPECT_TRUE(from_zero.converged);
  EXPECT_EQ(products, from_zero.iterations);
  products = 0;
  const GmresResult from_guess = gmres(counted, {}, b, warm, 1e-10, 1000, 200);
  EXPECT_TRUE(from_guess.converged);
  EXPECT_EQ(products, from_guess.iterations + 1);
  for (std::size_t i = 0; i < kN; ++i) EXPECT_NEAR(cold[i], exact[i], 1e-7);
}

TEST(Memory, FieldSizedBlocksStartOnHugePagesInCxxAndInPetsc) {
  // The programs' operator new (linked into this test) and PETSc's allocator both give a
  // field-sized block a 2 MiB boundary (what lets the kernel back it by huge pages); small blocks
  // are malloc's.
  const std::vector<double> field(memory::kLargeBlock / sizeof(double));
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(field.data()) % memory::kHugePage, 0u);
  linear::ensure_petsc();
  Vec v = nullptr;
  ASSERT_EQ(VecCreateSeq(PETSC_COMM_SELF, static_cast<PetscInt>(field.size()), &v), 0);
  PetscScalar* values = nullptr;
  ASSERT_EQ(VecGetArray(v, &values), 0);
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(values) % memory::kHugePage, 0u);
  EXPECT_EQ(values[field.size() - 1], 0.0);  // PETSc's zeroed allocation stays zeroed
  VecRestoreArray(v, &values);
  VecDestroy(&v);
  const std::vector<double> small(100, 1.0);
  EXPECT_EQ(small[99], 1.0);
}

TEST(GraphPoisson, SolvesTheLaplacianOfARingOfRingsExactly) {
  // Nodes on a 6 x 9 torus-like grid (rings along one index, chains along the other).
  const std::size_t rows = 6, cols = 9, n = rows * cols;
  std::vector<std::pair<std::size_t, std::size_t>> edges;
  for (std::size_t r = 0; r < rows; ++r)
    for (std::size_t c = 0; c < cols; ++c) {
      edges.emplace_back(r * cols + c, r * cols + (c + 1) % cols);
      if (r + 1 < rows) edges.emplace_back(r * cols + c, (r + 1) * cols + c);
    }
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<std::vector<double>> rhs(2, std::vector<double>(n));
  for (auto& r : rhs) {
    double mean = 0.0;
    for (double& v : r) mean += (v = u(rng));
    for (double& v : r) v -= mean / static_cast<double>(n);
  }
  const auto original = rhs;
  linear::solve_graph_poisson(n, edges, rhs);
  for (std::size_t k = 0; k < rhs.size(); ++k) {
    EXPECT_EQ(rhs[k][0], 0.0);
    std::vector<double> lp(n, 0.0);
    for (const auto& [a, b] : edges) {
      lp[a] += rhs[k][a] - rhs[k][b];
      lp[b] -= rhs[k][a] - rhs[k][b];
    }
    for (std::size_t i = 0; i < n; ++i) EXPECT_NEAR(lp[i], original[k][i], 1e-13);
  }
}

}  // namespace
}  // namespace ordinate
