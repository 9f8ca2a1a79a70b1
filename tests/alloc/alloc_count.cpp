// Counts every heap allocation the process makes while the controller runs, and fails unless there
// are none. The hook is glibc symbol interposition: this executable defines malloc, calloc, realloc,
// free, aligned_alloc, posix_memalign and memalign, so every caller in the process (our code, libstdc++,
// libc itself) reaches them; they count and forward to glibc's __libc_* entry points. operator new /
// delete are replaced as well (counted separately). Before the run, one deliberate malloc and one
// deliberate new must each be counted exactly once, proving the hook is live.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <new>

#include "firmware/control/defaults.hpp"
#include "firmware/control/fuzzy_pid.hpp"
#include "firmware/control/speed_gain.hpp"

extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void __libc_free(void*);
void* __libc_memalign(std::size_t, std::size_t);
}

namespace {
bool g_counting = false;
std::size_t g_mallocs = 0, g_news = 0, g_frees = 0;
void count_malloc() {
  if (g_counting) ++g_mallocs;
}
}  // namespace

extern "C" {
void* malloc(std::size_t n) {
  count_malloc();
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t m) {
  count_malloc();
  return __libc_calloc(n, m);
}
void* realloc(void* p, std::size_t n) {
  count_malloc();
  return __libc_realloc(p, n);
}
void free(void* p) {
  if (g_counting && p) ++g_frees;
  __libc_free(p);
}
void* aligned_alloc(std::size_t a, std::size_t n) {
  count_malloc();
  return __libc_memalign(a, n);
}
void* memalign(std::size_t a, std::size_t n) {
  count_malloc();
  return __libc_memalign(a, n);
}
int posix_memalign(void** out, std::size_t a, std::size_t n) {
  count_malloc();
  *out = __libc_memalign(a, n);
  return *out ? 0 : 12;  // ENOMEM
}
}

void* operator new(std::size_t n) {
  if (g_counting) ++g_news;
  if (void* p = __libc_malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept {
  if (g_counting && p) ++g_frees;
  __libc_free(p);
}
void operator delete[](void* p) noexcept { operator delete(p); }
void operator delete(void* p, std::size_t) noexcept { operator delete(p); }
void operator delete[](void* p, std::size_t) noexcept { operator delete(p); }

namespace {

void start() {
  g_mallocs = g_news = g_frees = 0;
  g_counting = true;
}
void stop() { g_counting = false; }

// The compiler may elide a new/delete pair or a malloc/free pair it can see; volatile pointers keep them.
void deliberate_allocations() {
  void* volatile m = std::malloc(24);
  int* volatile n = new int(7);
  delete n;
  std::free(m);
}

volatile std::int32_t g_sink = 0;

}  // namespace

int main() {
  using namespace bf::control;
  using bf::fx::q16;
  constexpr int kSteps = 100000;

  start();
  deliberate_allocations();
  stop();
  const std::size_t proof_m = g_mallocs, proof_n = g_news, proof_f = g_frees;
  std::printf("hook check: deliberate malloc + new counted as %zu malloc, %zu new, %zu free\n", proof_m, proof_n, proof_f);
  if (proof_m != 1 || proof_n != 1 || proof_f != 2) {
    std::printf("FAIL: the allocation hook does not see allocations (expected 1 malloc, 1 new, 2 frees)\n");
    return 1;
  }

  const FuzzyPidConfig cfg = default_fuzzy_pid_config();
  const SpeedGainConfig sg = default_speed_gain_config();
  FuzzyPidState st{};
  int fc2_cycles = 0, saturated = 0;
  std::uint32_t x = 12345;
  q16 f = q16::zero();
  start();
  for (int k = 0; k < kSteps; ++k) {
    // Reference 15 N with blocks of large disturbances so FC2 switches on and off; measured force from
    // a crude first-order response to the correction plus noise (all fixed point, no heap).
    const q16 f_ref = q16::from_int((k / 500) % 4 == 3 ? 30 : 15);
    x = x * 1664525u + 1013904223u;
    const q16 noise = q16::from_raw(static_cast<std::int32_t>(x >> 16) - 32768);  // +-0.5 N
    const q16 lim = correction_limit(sg, f_ref - f);
    const FuzzyPidOutput o = update(cfg, st, f_ref, f + noise, lim);
    f = f + o.u * 15;  // 15 N/mm contact
    fc2_cycles += o.fc2_on;
    saturated += o.saturated;
    g_sink = g_sink + o.u.raw();
  }
  stop();
  std::printf("%d full controller steps (FC1+FC2+PID+speed gain; FC2 on in %d, clamped in %d): %zu malloc, %zu new, %zu free\n",
              kSteps, fc2_cycles, saturated, g_mallocs, g_news, g_frees);
  if (g_mallocs != 0 || g_news != 0 || g_frees != 0) {
    std::printf("FAIL: the controller allocated\n");
    return 1;
  }
  if (fc2_cycles == 0 || fc2_cycles == kSteps) {
    std::printf("FAIL: the run did not exercise both FC2 states\n");
    return 1;
  }
  std::printf("PASS: no allocation\n");
  return 0;
}
