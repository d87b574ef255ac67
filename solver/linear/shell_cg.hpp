#pragma once
// Conjugate gradients over a shell matrix, the form of DSA's diffusion solves (serial and
// across ranks, solver/core/diffusion*.cpp): the product and the diagonal are the
// operator's own, the preconditioner Jacobi (from that diagonal), the stopping rule the
// true residual ||r|| <= tolerance ||b|| whatever the preconditioner. Included only by
// files that call PETSc.

#include <petscksp.h>

namespace ordinate::linear {

struct ShellCg {
  Mat matrix = nullptr;
  KSP ksp = nullptr;
};

using ShellProduct = PetscErrorCode (*)(Mat, Vec, Vec);  // y = A x
using ShellDiagonal = PetscErrorCode (*)(Mat, Vec);      // d = diag(A)

/// A solver of `local` rows on this rank, `global` over `comm`; `context` is what the
/// operations get from MatShellGetContext. Options prefix `prefix` ("diffusion_").
ShellCg make_shell_cg(MPI_Comm comm, PetscInt local, PetscInt global, void* context,
                      ShellProduct multiply, ShellDiagonal diagonal, const char* prefix,
                      const char* solve);
/// Solves from x = 0 (x's values are overwritten) to `tolerance`; returns the iterations.
int solve_shell_cg(const ShellCg& cg, Vec b, Vec x, double tolerance, const char* solve);
void destroy(ShellCg& cg);

}  // namespace ordinate::linear
