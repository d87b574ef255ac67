// The executable's allocation policy: linked into `ordinate` and `ordinate-bench` only
// (the library leaves the process's allocator alone; a program embedding it keeps its own).
//
// Every C++ allocation goes through memory::allocate (solver/linear/memory.hpp says why:
// field-sized blocks on huge pages), and freed memory is kept for reuse instead of being
// returned to the kernel, so a field-sized temporary does not page-fault afresh each use.

#include <malloc.h>

#include <cstddef>
#include <cstdlib>
#include <new>

#include "solver/linear/memory.hpp"

namespace {

// Before any field is allocated (mallopt may be called at any time).
const bool kept_when_freed = [] {
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  return true;
}();

}  // namespace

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
