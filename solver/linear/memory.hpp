#pragma once
// How the process takes memory for its fields (angular fluxes, Krylov directions, DSA
// vectors: megabytes each, allocated per solve and touched in full).
//
// Two costs, both in the kernel's page faults rather than in Ordinate's loops:
//  - glibc returns every freed block over 128 KiB to the kernel, so a temporary the size
//    of a field page-faults afresh on every use. The programs keep freed memory.
//  - the first touch of a fresh field faults once per 4 KiB page, a large share of a
//    Krylov solve whose directions are fresh fields. Blocks of kLargeBlock and more are
//    aligned to 2 MiB and advised as transparent huge pages (where the kernel allows
//    them: `madvise` mode is the common default), which fault 512 times less often.
// PETSc's allocations (PetscMallocSet, in petsc_runtime.cpp) go through `allocate`, and so
// do the executables' C++ allocations (solver/app/process_allocator.cpp, linked into the
// programs only, which also keeps freed memory for reuse).

#include <cstddef>

namespace ordinate::memory {

/// Blocks this large are field-sized: huge-page backed.
constexpr std::size_t kLargeBlock = std::size_t{8} << 20;
constexpr std::size_t kHugePage = std::size_t{2} << 20;

/// `bytes` of memory released with std::free; nullptr when none is left.
void* allocate(std::size_t bytes) noexcept;

/// Zeroes a block; one of kLargeBlock and more is split in huge pages over the OpenMP
/// threads (omp_get_max_threads: the run's --threads), since zeroing a fresh block is
/// mostly its first-touch page faults, which every thread takes for its own pages:
/// PETSc zeroes each new Krylov direction (the 2D bump's GMRES: ~15 of 26 MB each).
void clear(void* block, std::size_t bytes) noexcept;

}  // namespace ordinate::memory
