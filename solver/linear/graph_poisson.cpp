#include "solver/linear/graph_poisson.hpp"

#include <petscksp.h>

#include "solver/linear/petsc_runtime.hpp"
#include "solver/linear/petsc_util.hpp"

namespace ordinate::linear {
namespace {

void check(PetscErrorCode code, const char* call) {
  linear::check(code, call, "graph Poisson solve");
}

}  // namespace

void solve_graph_poisson(std::size_t nodes,
                         const std::vector<std::pair<std::size_t, std::size_t>>& edges,
                         std::vector<std::vector<double>>& rhs) {
  if (nodes < 2) {
    for (auto& r : rhs) r.assign(nodes, 0.0);
    return;
  }
  ensure_petsc();
  // Unknowns 1..n-1 as rows 0..n-2; edges to node 0 keep only their diagonal part.
  const auto n = static_cast<PetscInt>(nodes - 1);
  std::vector<PetscInt> degree(nodes, 0);
  for (const auto& [a, b] : edges) ++degree[a], ++degree[b];
  std::vector<PetscInt> nonzeros(nodes - 1);
  for (std::size_t i = 1; i < nodes; ++i) nonzeros[i - 1] = degree[i] + 1;
  Mat L = nullptr;
  check(MatCreateSeqAIJ(PETSC_COMM_SELF, n, n, 0, nonzeros.data(), &L), "MatCreateSeqAIJ");
  for (std::size_t i = 1; i < nodes; ++i) {
    const auto row = static_cast<PetscInt>(i - 1);
    check(MatSetValue(L, row, row, static_cast<PetscScalar>(degree[i]), ADD_VALUES), "MatSetValue");
  }
  for (const auto& [a, b] : edges) {
    if (a == 0 || b == 0 || a == b) continue;
    const auto i = static_cast<PetscInt>(a - 1), j = static_cast<PetscInt>(b - 1);
    check(MatSetValue(L, i, j, -1.0, ADD_VALUES), "MatSetValue");
    check(MatSetValue(L, j, i, -1.0, ADD_VALUES), "MatSetValue");
  }
  check(MatAssemblyBegin(L, MAT_FINAL_ASSEMBLY), "MatAssemblyBegin");
  check(MatAssemblyEnd(L, MAT_FINAL_ASSEMBLY), "MatAssemblyEnd");
  KSP ksp = nullptr;
  check(KSPCreate(PETSC_COMM_SELF, &ksp), "KSPCreate");
  check(KSPSetOperators(ksp, L, L), "KSPSetOperators");
  check(KSPSetType(ksp, KSPPREONLY), "KSPSetType");
  PC pc = nullptr;
  check(KSPGetPC(ksp, &pc), "KSPGetPC");
  check(PCSetType(pc, PCCHOLESKY), "PCSetType");
  Vec b = nullptr, x = nullptr;
  check(VecCreateSeq(PETSC_COMM_SELF, n, &b), "VecCreateSeq");
  check(VecDuplicate(b, &x), "VecDuplicate");
  for (auto& r : rhs) {
    PetscScalar* v = nullptr;
    check(VecGetArray(b, &v), "VecGetArray");
    std::copy(r.begin() + 1, r.end(), v);
    check(VecRestoreArray(b, &v), "VecRestoreArray");
    check(KSPSolve(ksp, b, x), "KSPSolve");
    const PetscScalar* p = nullptr;
    check(VecGetArrayRead(x, &p), "VecGetArrayRead");
    r[0] = 0.0;
    std::copy(p, p + n, r.begin() + 1);
    check(VecRestoreArrayRead(x, &p), "VecRestoreArrayRead");
  }
  VecDestroy(&x);
  VecDestroy(&b);
  KSPDestroy(&ksp);
  MatDestroy(&L);
}

}  // namespace ordinate::linear
