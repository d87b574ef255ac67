#include "solver/linear/memory.hpp"

#include <sys/mman.h>

#include <algorithm>
#include <cstddef>
#include <cstdlib>
#include <cstring>

namespace ordinate::memory {

void* allocate(std::size_t bytes) noexcept {
  if (bytes < kLargeBlock) return std::malloc(bytes == 0 ? 1 : bytes);
  void* block = nullptr;
  if (posix_memalign(&block, kHugePage, bytes) != 0) return nullptr;
  // Advice only: a kernel without transparent huge pages refuses it, and the block is
  // as good as malloc's.
  (void)madvise(block, bytes / kHugePage * kHugePage, MADV_HUGEPAGE);
  return block;
}

void clear(void* block, std::size_t bytes) noexcept {
  auto* bytes_of = static_cast<unsigned char*>(block);
  if (bytes < kLargeBlock) {
    std::memset(bytes_of, 0, bytes);
    return;
  }
  const auto pages = static_cast<std::ptrdiff_t>((bytes + kHugePage - 1) / kHugePage);
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t p = 0; p < pages; ++p) {
    const std::size_t at = static_cast<std::size_t>(p) * kHugePage;
    std::memset(bytes_of + at, 0, std::min(kHugePage, bytes - at));
  }
}

}  // namespace ordinate::memory
