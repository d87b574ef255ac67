#include "solver/linear/shell_cg.hpp"

#include "solver/linear/petsc_util.hpp"

namespace ordinate::linear {

ShellCg make_shell_cg(MPI_Comm comm, PetscInt local, PetscInt global, void* context,
                      ShellProduct multiply, ShellDiagonal diagonal, const char* prefix,
                      const char* solve) {
  ShellCg cg;
  check(MatCreateShell(comm, local, local, global, global, context, &cg.matrix), "MatCreateShell",
        solve);
  check(MatShellSetOperation(cg.matrix, MATOP_MULT, reinterpret_cast<void (*)(void)>(multiply)),
        "MatShellSetOperation", solve);
  check(MatShellSetOperation(cg.matrix, MATOP_GET_DIAGONAL,
                             reinterpret_cast<void (*)(void)>(diagonal)),
        "MatShellSetOperation", solve);
  check(MatSetOption(cg.matrix, MAT_SYMMETRIC, PETSC_TRUE), "MatSetOption", solve);
  check(KSPCreate(comm, &cg.ksp), "KSPCreate", solve);
  check(KSPSetOperators(cg.ksp, cg.matrix, cg.matrix), "KSPSetOperators", solve);
  check(KSPSetType(cg.ksp, KSPCG), "KSPSetType", solve);
  PC pc = nullptr;
  check(KSPGetPC(cg.ksp, &pc), "KSPGetPC", solve);
  check(PCSetType(pc, PCJACOBI), "PCSetType", solve);
  // The iteration cap is far beyond what Jacobi-CG needs.
  check(KSPSetNormType(cg.ksp, KSP_NORM_UNPRECONDITIONED), "KSPSetNormType", solve);
  check(KSPSetTolerances(cg.ksp, 1e-3, 0.0, PETSC_DEFAULT, 10 * global + 100), "KSPSetTolerances",
        solve);
  check(KSPSetOptionsPrefix(cg.ksp, prefix), "KSPSetOptionsPrefix", solve);
  check(KSPSetFromOptions(cg.ksp), "KSPSetFromOptions", solve);
  return cg;
}

int solve_shell_cg(const ShellCg& cg, Vec b, Vec x, double tolerance, const char* solve) {
  PetscInt max_iterations = 0;
  check(KSPGetTolerances(cg.ksp, nullptr, nullptr, nullptr, &max_iterations), "KSPGetTolerances",
        solve);
  check(KSPSetTolerances(cg.ksp, tolerance, 0.0, PETSC_DEFAULT, max_iterations), "KSPSetTolerances",
        solve);
  check(VecSet(x, 0.0), "VecSet", solve);
  check(KSPSolve(cg.ksp, b, x), "KSPSolve", solve);
  PetscInt iterations = 0;
  KSPGetIterationNumber(cg.ksp, &iterations);
  return static_cast<int>(iterations);
}

void destroy(ShellCg& cg) {
  KSPDestroy(&cg.ksp);
  MatDestroy(&cg.matrix);
}

}  // namespace ordinate::linear
