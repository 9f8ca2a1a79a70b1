// Golden vectors: the same fixed input sequences through the firmware's arithmetic, hashed.
// The expected hashes are ONE set of constants for every build: the host test program
// (tests/target/CMakeLists.txt, x86-64) and the on-target image (boards/qemu-mps2-an500,
// Cortex-M7 under QEMU) must both reproduce them bit for bit. Fixed point makes that possible;
// this test makes it checked (int64 vs long long, shifts of negative values, division rounding,
// long double literals are where ports differ).
//
// When a deliberate change (a retune of the defaults, a new rounding) moves a hash, the failure
// message prints the new value: check that host and target agree on it, then update kGolden*.
#include <cstdint>

#include "firmware/control/defaults.hpp"
#include "firmware/control/fuzzy_pid.hpp"
#include "firmware/control/speed_gain.hpp"
#include "firmware/fixed/trig.hpp"
#include "firmware/sensing/gravity_compensation.hpp"

#include <CppUTest/TestHarness.h>

namespace {

using namespace bf;
using namespace bf::fx::literals;

// FNV-1a, 64 bit, over each value's 4 bytes, least significant first (byte order fixed here, not
// taken from the machine).
struct Fnv1a {
  std::uint64_t h = 0xcbf29ce484222325ull;
  void add(std::int32_t v) {
    const auto u = static_cast<std::uint32_t>(v);
    for (int i = 0; i < 4; ++i) {
      h ^= (u >> (8 * i)) & 0xFFu;
      h *= 0x100000001b3ull;
    }
  }
};

struct Lcg {  // Numerical Recipes LCG: the same sequence everywhere
  std::uint32_t s;
  std::int32_t next(std::int32_t amplitude) {  // uniform in [-amplitude, amplitude]
    s = s * 1664525u + 1013904223u;
    return static_cast<std::int32_t>((s >> 8) % static_cast<std::uint32_t>(2 * amplitude + 1)) - amplitude;
  }
};

// Force profile (N): approach, step into FC2's region, settle, lose contact, come back.
q16 profile(int k) {
  if (k < 50) return 0_q16;
  if (k < 300) return 45_q16;
  if (k < 900) return q16::from_int(20 + (k % 11) - 5);
  if (k < 1000) return -5_q16;
  return 20_q16;
}

std::uint64_t control_sequence_hash(control::TuningMode mode) {
  control::FuzzyPidConfig c = control::default_fuzzy_pid_config();
  c.mode = mode;
  const control::SpeedGainConfig sg = control::default_speed_gain_config();
  control::FuzzyPidState s{};
  Lcg rng{42};
  Fnv1a h;
  for (int k = 0; k < 2000; ++k) {
    const q16 f = profile(k) + q16::from_raw(rng.next(60000));
    const q16 f_ref = 20_q16;
    const q16 lim = control::correction_limit(sg, fx::abs(f_ref - f));
    const control::FuzzyPidOutput o = control::update(c, s, f_ref, f, lim);
    for (q16 v : {lim, o.u, o.e, o.ec, o.dkp, o.dki, o.dkd, o.lambda_p, o.lambda_d, o.gains.kp, o.gains.ki,
                  o.gains.kd, o.p_term, o.i_term, o.d_term})
      h.add(v.raw());
    h.add((o.fc2_on ? 1 : 0) | (o.saturated ? 2 : 0));
  }
  return h.h;
}

std::uint64_t trig_hash() {
  Fnv1a h;
  for (std::int64_t raw = -(std::int64_t{720} << 16); raw <= (std::int64_t{720} << 16); raw += 7919) {
    const fx::SinCos t = fx::sincos_deg(q16::from_raw(static_cast<std::int32_t>(raw)));
    h.add(t.sin.raw());
    h.add(t.cos.raw());
  }
  return h.h;
}

std::uint64_t gravity_hash() {
  sensing::GravityConfig g{};
  g.zero[0] = 1.5_q16;
  g.zero[2] = -3.25_q16;
  g.zero[4] = -0.125_q16;
  g.weight_n = 41.2_q16;
  g.cog_mm = {3.5_q16, -1.25_q16, 92_q16};
  g.base_tilt_x_deg = 0.5_q16;
  g.base_tilt_y_deg = -0.25_q16;
  g.sensor_abc_deg = {30_q16, 0_q16, 0_q16};
  g.belt_abc_deg = {10_q16, 80_q16, 175_q16};
  const sensing::GravityModel m = sensing::prepare(g);
  Lcg rng{7};
  Fnv1a h;
  for (int k = 0; k < 500; ++k) {
    Wrench6 raw{};
    for (std::size_t i = 0; i < 6; ++i) raw[i] = q16::from_raw(rng.next(i < 3 ? 40 << 16 : 2 << 16));
    const Pose6 p{q16::from_raw(rng.next(900 << 16)), q16::from_raw(rng.next(900 << 16)), q16::from_raw(rng.next(900 << 16)),
                  q16::from_raw(rng.next(180 << 16)), q16::from_raw(rng.next(90 << 16)), q16::from_raw(rng.next(180 << 16))};
    const Wrench6 w = sensing::compensate(m, raw, p);
    for (std::size_t i = 0; i < 6; ++i) h.add(w[i].raw());
  }
  return h.h;
}

void check_hash(const char* what, std::uint64_t expected, std::uint64_t actual) {
  CHECK_TEXT(expected == actual,
             StringFromFormat("%s: golden hash 0x%08lx%08lx, this build computes 0x%08lx%08lx", what,
                              static_cast<unsigned long>(expected >> 32), static_cast<unsigned long>(expected & 0xFFFFFFFFu),
                              static_cast<unsigned long>(actual >> 32), static_cast<unsigned long>(actual & 0xFFFFFFFFu))
                 .asCharString());
}

// The constants every build must reproduce (first computed on x86-64 -O0 and on Cortex-M7 -O2
// under QEMU: identical). History: dual fuzzy PID moved with fbc07e5 (Table 1 centre retune;
// host and target agreed on the new value). Instruction-budget work (docs/mcu.md): dual fuzzy PID
// moved when inference became one rounding over the 4 firing rules (FiringRules) instead of three
// lerps; gravity when compensate() became M (S_F - zero) - M S_G with constant g_T (fewer, other
// roundings). Trig and fixed-gain PID stayed bit-identical through the same work.
// Issue part 3 (delay-aware defaults, FC2 raising the binding limit) moved the dual fuzzy PID
// (host and target_tests under QEMU mps2-an500 agree on the new value). Issue 13's tuned defaults
// (base gains, FC1 domains and ranges, FC2 at 1.5 N, i_limit 0.064) moved both: the fixed-gain
// sequence runs on the default configuration (its integral limit, its base gains).
constexpr std::uint64_t kGoldenDualFuzzyPid = 0xca9937b4a4b52346ull;  // issue 13: tuned defaults
constexpr std::uint64_t kGoldenFixedGainPid = 0xfb7b87f151c4e012ull;  // issue 13: the default configuration it starts from
constexpr std::uint64_t kGoldenTrig = 0x32a1f1a32d75de72ull;
constexpr std::uint64_t kGoldenGravity = 0x36f66fd3d20de5ccull;

}  // namespace

TEST_GROUP(GoldenVectors){};

TEST(GoldenVectors, DualFuzzyPidWithSpeedGainOver2000Cycles) {
  check_hash("dual fuzzy PID", kGoldenDualFuzzyPid, control_sequence_hash(control::TuningMode::Dual));
}

TEST(GoldenVectors, FixedGainPidOver2000Cycles) {
  check_hash("fixed-gain PID", kGoldenFixedGainPid, control_sequence_hash(control::TuningMode::FixedGain));
}

TEST(GoldenVectors, SinCosOverFourTurns) { check_hash("sincos_deg", kGoldenTrig, trig_hash()); }

TEST(GoldenVectors, GravityCompensationInto500Poses) {
  check_hash("gravity compensation", kGoldenGravity, gravity_hash());
}
