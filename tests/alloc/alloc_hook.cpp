// The allocation counter of alloc_hook.hpp: glibc symbol interposition (this object defines the
// allocation functions, so the dynamic linker binds every caller in the process to them).
#include "tests/alloc/alloc_hook.hpp"

#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <new>

extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void __libc_free(void*);
void* __libc_memalign(std::size_t, std::size_t);
}

namespace {
std::atomic<bool> g_counting{false};
std::atomic<std::size_t> g_mallocs{0}, g_news{0}, g_frees{0};
void count(std::atomic<std::size_t>& c) {
  if (g_counting.load(std::memory_order_relaxed)) c.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

extern "C" {
void* malloc(std::size_t n) {
  count(g_mallocs);
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t m) {
  count(g_mallocs);
  return __libc_calloc(n, m);
}
void* realloc(void* p, std::size_t n) {
  count(g_mallocs);
  return __libc_realloc(p, n);
}
void free(void* p) {
  if (p) count(g_frees);
  __libc_free(p);
}
void* aligned_alloc(std::size_t a, std::size_t n) {
  count(g_mallocs);
  return __libc_memalign(a, n);
}
void* memalign(std::size_t a, std::size_t n) {
  count(g_mallocs);
  return __libc_memalign(a, n);
}
int posix_memalign(void** out, std::size_t a, std::size_t n) {
  count(g_mallocs);
  *out = __libc_memalign(a, n);
  return *out ? 0 : 12;  // ENOMEM
}
}

void* operator new(std::size_t n) {
  count(g_news);
  if (void* p = __libc_malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept {
  if (p) count(g_frees);
  __libc_free(p);
}
void operator delete[](void* p) noexcept { operator delete(p); }
void operator delete(void* p, std::size_t) noexcept { operator delete(p); }
void operator delete[](void* p, std::size_t) noexcept { operator delete(p); }

namespace bf::alloc {

void start() {
  g_mallocs = 0;
  g_news = 0;
  g_frees = 0;
  g_counting = true;
}
void stop() { g_counting = false; }
Counts counts() { return Counts{g_mallocs.load(), g_news.load(), g_frees.load()}; }

bool self_check(Counts* seen) {
  start();
  // The compiler may elide a new/delete or malloc/free pair it can see; volatile pointers keep them.
  void* volatile m = std::malloc(24);
  int* volatile n = new int(7);
  delete n;
  std::free(m);
  stop();
  const Counts c = counts();
  if (seen != nullptr) *seen = c;
  return c.mallocs == 1 && c.news == 1 && c.frees == 2;
}

}  // namespace bf::alloc
