// Heap-guard probe: a global operator new. Must fail the production link with linker/sections.ld's
// "FORBIDDEN: global operator new" ASSERT (ctest heap_guard_rejects_new).
#include <new>

#include "tests/target/heap_guard/syscall_stubs.hpp"

struct Big {
  int v[16];
};

int main() {
  Big* volatile p = new Big{};
  const int rc = p->v[0];
  delete p;
  return rc;
}
