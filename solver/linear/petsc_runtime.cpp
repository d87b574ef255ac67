#include "solver/linear/petsc_runtime.hpp"

#include <petscsys.h>

#include <cstdlib>
#include <cstring>
#include <stdexcept>

#include "solver/linear/memory.hpp"

namespace ordinate::linear {
namespace {

bool started = false;

// PETSc's vectors (GMRES directions, DSA and diffusion vectors) are fields too: they take
// the same memory as the C++ side (solver/linear/memory.hpp says why). PETSc needs
// PETSC_MEMALIGN (16) bytes of alignment, which malloc and the 2 MiB blocks give.
PetscErrorCode allocate(size_t bytes, PetscBool clear, int, const char[], const char[],
                        void** result) {
  // Zero bytes are no block, as PETSc's own allocator has it (PETSc keeps no pointer to free).
  if (bytes == 0) {
    *result = nullptr;
    return 0;
  }
  *result = memory::allocate(bytes);
  if (!*result) return PETSC_ERR_MEM;
  if (clear) memory::clear(*result, bytes);
  return 0;
}

PetscErrorCode release(void* block, int, const char[], const char[]) {
  std::free(block);
  return 0;
}

PetscErrorCode reallocate(size_t bytes, int, const char[], const char[], void** result) {
  if (bytes == 0) {
    std::free(*result);
    *result = nullptr;
    return 0;
  }
  void* grown = std::realloc(*result, bytes);
  if (!grown) return PETSC_ERR_MEM;
  *result = grown;
  return 0;
}

}  // namespace

bool launched_by_mpi() {
  // OpenMPI's mpirun sets OMPI_COMM_WORLD_SIZE; PMIx and Hydra launchers set the others.
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_SIZE"})
    if (std::getenv(name)) return true;
  return false;
}

void ensure_petsc(const std::string& options) {
  if (!started) {
    // A process not started by mpirun is an MPI singleton; without this OpenMPI starts a
    // daemon for it (0.73 s instead of 0.41 s to MPI_Init, measured), which only
    // MPI_Comm_spawn would need. A user's own setting wins.
    if (!launched_by_mpi()) setenv("OMPI_MCA_ess_singleton_isolated", "1", 0);
    // PETSc's signal handlers would take SIGINT and SIGTERM from Ordinate's own (an
    // interrupted run writes what it has) and turn a floating-point trap into its abort.
    char program[] = "ordinate", no_handlers[] = "-no_signal_handler";
    char* arguments[] = {program, no_handlers, nullptr};
    int count = 2;
    char** vector = arguments;
    if (PetscMallocSet(allocate, release, reallocate) != 0 ||
        PetscInitialize(&count, &vector, nullptr, nullptr) != 0)
      throw std::runtime_error("PETSc failed to start (PetscInitialize)");
    started = true;
    std::atexit(finalize_petsc);
  }
  if (!options.empty() && PetscOptionsInsertString(nullptr, options.c_str()) != 0)
    throw std::runtime_error("PETSc rejected the options \"" + options + "\"");
  // PETSc starts its performance log in PetscInitialize when -log_view is among the
  // options it sees there; one given in the deck arrives later and needs the log started
  // here (PETSc would otherwise fail at exit, where it prints the log).
  PetscBool log_view = PETSC_FALSE;
  if (!options.empty() && PetscOptionsHasName(nullptr, nullptr, "-log_view", &log_view) == 0 &&
      log_view && PetscLogDefaultBegin() != 0)
    throw std::runtime_error("PETSc could not start the log that -log_view prints");
}

bool petsc_running() { return started; }

int rank_count() {
  if (!started) return 1;
  int size = 1;
  MPI_Comm_size(PETSC_COMM_WORLD, &size);
  return size;
}

int rank() {
  if (!started) return 0;
  int r = 0;
  MPI_Comm_rank(PETSC_COMM_WORLD, &r);
  return r;
}

void finalize_petsc() {
  if (!started) return;
  started = false;
  PetscFinalize();
}

}  // namespace ordinate::linear
