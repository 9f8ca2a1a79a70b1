// Heap-guard probe: deliberately allocating code. Linking it into a production memory map must
// fail with linker/sections.ld's "FORBIDDEN: C heap" ASSERT (ctest heap_guard_rejects_malloc);
// with --defsym=__ALLOW_HEAP__=1 the same objects link (heap_guard_opt_out_links_malloc).
#include <cstdlib>

#include "tests/target/heap_guard/syscall_stubs.hpp"

int main() {
  void* volatile p = std::malloc(64);
  std::free(p);
  return p == nullptr ? 1 : 0;
}
