// Counts every heap allocation the process makes while the controller runs, and fails unless there
// are none (the hook: alloc_hook.hpp). Before the run, one deliberate malloc and one deliberate new
// must each be counted exactly once, proving the hook is live.
#include <cstddef>
#include <cstdint>
#include <cstdio>

#include "firmware/control/defaults.hpp"
#include "firmware/control/fuzzy_pid.hpp"
#include "firmware/control/speed_gain.hpp"

#include "tests/alloc/alloc_hook.hpp"

namespace {
volatile std::int32_t g_sink = 0;
}  // namespace

int main() {
  using namespace bf::control;
  using bf::fx::q16;
  constexpr int kSteps = 100000;

  namespace alloc = bf::alloc;
  alloc::Counts proof;
  const bool hooked = alloc::self_check(&proof);
  std::printf("hook check: deliberate malloc + new counted as %zu malloc, %zu new, %zu free\n", proof.mallocs, proof.news, proof.frees);
  if (!hooked) {
    std::printf("FAIL: the allocation hook does not see allocations (expected 1 malloc, 1 new, 2 frees)\n");
    return 1;
  }

  const FuzzyPidConfig cfg = default_fuzzy_pid_config();
  const SpeedGainConfig sg = default_speed_gain_config();
  FuzzyPidState st{};
  int fc2_cycles = 0, saturated = 0;
  std::uint32_t x = 12345;
  q16 f = q16::zero();
  alloc::start();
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
  alloc::stop();
  const alloc::Counts c = alloc::counts();
  std::printf("%d full controller steps (FC1+FC2+PID+speed gain; FC2 on in %d, clamped in %d): %zu malloc, %zu new, %zu free\n",
              kSteps, fc2_cycles, saturated, c.mallocs, c.news, c.frees);
  if (c.mallocs != 0 || c.news != 0 || c.frees != 0) {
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
