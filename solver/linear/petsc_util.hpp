#pragma once
// Small helpers shared by the files that call PETSc (included only by them).

#include <petscvec.h>

#include <stdexcept>
#include <string>

namespace ordinate::linear {

/// A PETSc call that failed becomes an exception naming the call and the solve.
inline void check(PetscErrorCode code, const char* call, const char* solve) {
  if (code != 0)
    throw std::runtime_error(std::string("PETSc failed in ") + call + " (" + solve + ")");
}

/// Runs f(in's values, out's values) between PETSc's array accessors: the body of a
/// shell matrix's product or a shell preconditioner's application.
template <class F>
PetscErrorCode with_arrays(Vec in, Vec out, F&& f) {
  const PetscScalar* x = nullptr;
  PetscScalar* y = nullptr;
  PetscCall(VecGetArrayRead(in, &x));
  PetscCall(VecGetArray(out, &y));
  f(x, y);
  PetscCall(VecRestoreArray(out, &y));
  PetscCall(VecRestoreArrayRead(in, &x));
  return 0;
}

}  // namespace ordinate::linear
