#include "solver/core/memory.hpp"

#include <malloc.h>
#include <sys/mman.h>

#include <algorithm>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <new>

namespace ordinate::memory {

namespace {

// Freed memory is kept for reuse from the start of the process (before any field is
// allocated; mallopt may be called at any time).
const bool kept_when_freed = [] {
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  return true;
}();

}  // namespace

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

// The replaceable global allocation functions ([new.delete.single]); libstdc++'s array,
// and nothrow forms call these.
void* operator new(std::size_t bytes) {
  for (;;) {
    if (void* block = ordinate::memory::allocate(bytes)) return block;
    const std::new_handler handler = std::get_new_handler();
    if (!handler) throw std::bad_alloc();
    handler();
  }
}

void operator delete(void* block) noexcept { std::free(block); }

void operator delete(void* block, std::size_t) noexcept { std::free(block); }
