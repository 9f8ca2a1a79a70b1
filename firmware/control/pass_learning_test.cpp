// The learned feedforward (pass_learning.hpp) on a delayed spring with an integrating feedback, as
// the cell's loop is: F[n] = L * (z[n - D] + d(n)) + noise, the feedback pressing k * (F_ref - F) per
// cycle, d the blade's deviation at the pass's cycle n (the same every pass unless a test says not).
#include "firmware/control/pass_learning.hpp"

#include <cmath>
#include <cstdint>
#include <vector>

#include <CppUTest/TestHarness.h>

using namespace bf::control;
using namespace bf::fx::literals;
using bf::fx::q16;

namespace {
constexpr double kPi = 3.14159265358979323846;

struct Pass {
  PassLearningConfig c{};
  PassLearningState s{};
  double l = 15, k = 0.012, f_ref = 15;  // loop gain k * L = 0.18 per cycle
  int delay = 3, cycles = 500;
  double noise_n = 0;
  std::uint32_t rng = 777;
  double dev_mm = 0.1, wavelength_cycles = 40;  // 0.1 mm at 160 ms: 6 Hz at 4 ms
  double phase = 0;                             // of the deviation: changes only if a test moves it
  Pass() { c.enabled = true; }
  double noise() {
    rng = rng * 1664525u + 1013904223u;
    return noise_n * ((static_cast<double>(rng >> 8) / 16777216.0) * 2 - 1);
  }
  double d(int n) const { return dev_mm * std::sin(2 * kPi * n / wavelength_cycles + phase); }
  // One pass from the steady state at F_ref; returns the RMS force error and the feedforward sent.
  struct Result {
    double rms = 0, ff_sum = 0;
    bool any_ff = false;
  };
  Result run(bool complete = true) {
    Result r;
    std::vector<double> z(static_cast<std::size_t>(cycles + delay + 1), f_ref / l);
    begin_pass(s);
    double sum = 0;
    for (int n = 0; n < cycles; ++n) {
      const double f = l * (z[static_cast<std::size_t>(n)] + d(n)) + noise();
      const double fb = k * (f_ref - f);
      const q16 ff = step(c, s, true, q16::from_double(fb), true);
      r.ff_sum += ff.to_double();
      r.any_ff = r.any_ff || ff != q16::zero();
      z[static_cast<std::size_t>(n + delay)] = z[static_cast<std::size_t>(n + delay - 1)] + fb + ff.to_double();
      if (n >= delay) sum += (f - f_ref) * (f - f_ref);
    }
    end_pass(s, complete);
    r.rms = std::sqrt(sum / (cycles - delay));
    return r;
  }
};

// A point every cycle, no lead, the whole correction learnt: the table is what the feedback did.
PassLearningConfig every_cycle_whole_gain() {
  PassLearningConfig c{};
  c.enabled = true;
  c.bin_cycles = 1;
  c.lead_cycles = 0;
  c.gain = q16::one();
  return c;
}
}  // namespace

TEST_GROUP(PassLearning){};

TEST(PassLearning, OffSendsNothingAndLearnsNothing) {
  Pass p;
  p.c.enabled = false;
  for (int i = 0; i < 3; ++i) CHECK_FALSE(p.run().any_ff);
  LONGS_EQUAL(0, p.s.passes);
}

TEST(PassLearning, TheFirstPassOnlyLearns) {
  Pass p;
  const auto r = p.run();
  CHECK_FALSE(r.any_ff);
  LONGS_EQUAL(1, p.s.passes);
  // samples z_j at cycles 4 j + 3 <= 499 (j = 0 .. 124): bins 0 .. 123 learnt
  LONGS_EQUAL(0, p.s.valid_lo);
  LONGS_EQUAL(124, p.s.valid_hi);
}

TEST(PassLearning, ARepeatedDeviationIsLearntAway) {
  Pass p;
  const double first = p.run().rms;
  double last = first;
  for (int i = 0; i < 6; ++i) last = p.run().rms;
  // 6 Hz is beyond what the delayed loop rejects: the feedback alone leaves a large error ...
  CHECK(first > 0.8);
  // ... the passes after it learn the deviation (the smoothing and the clock's first bins leave a little).
  CHECK(last < 0.25 * first);
}

TEST(PassLearning, NoiseThatDoesNotRepeatIsNotAmplified) {
  Pass p;
  p.dev_mm = 0;
  p.noise_n = 1.0;
  const double first = p.run().rms;
  double worst = 0;
  for (int i = 0; i < 10; ++i) worst = std::fmax(worst, p.run().rms);
  CHECK(worst < 1.15 * first);
}

TEST(PassLearning, ADeviationThatMovesDoesNotMakeThingsWorse) {
  // A different blade under the same program (the integrator did not reset): the learnt path is
  // wrong by a quarter wavelength, still bounded by the gain; the feedback remains.
  Pass p;
  for (int i = 0; i < 4; ++i) (void)p.run();
  p.phase = kPi / 2;
  Pass fresh;
  fresh.phase = kPi / 2;
  const double alone = fresh.run().rms;
  CHECK(p.run().rms < 1.6 * alone);
}

TEST(PassLearning, AFaultForgetsAndTheNextPassOnlyLearns) {
  Pass p;
  (void)p.run();
  (void)p.run(false);  // FORCE left for FAULT
  LONGS_EQUAL(0, p.s.passes);
  LONGS_EQUAL(0, p.s.valid_hi);
  CHECK_FALSE(p.run().any_ff);
  LONGS_EQUAL(1, p.s.passes);
}

TEST(PassLearning, ANewReferenceDuringThePassForgets) {
  Pass p;
  (void)p.run();
  begin_pass(p.s);
  (void)step(p.c, p.s, true, q16{}, true);
  (void)step(p.c, p.s, false, q16{}, true);  // the reference ramps again
  LONGS_EQUAL(0, p.s.passes);
  CHECK_FALSE(p.s.in_pass);
  end_pass(p.s, true);
  LONGS_EQUAL(0, p.s.passes);
}

TEST(PassLearning, TheClockWaitsForTheReference) {
  Pass p;
  (void)p.run();
  begin_pass(p.s);
  for (int i = 0; i < 50; ++i) LONGS_EQUAL(0, step(p.c, p.s, false, 0.01_q16, true).raw());
  CHECK_FALSE(p.s.reached);
  LONGS_EQUAL(1, p.s.passes);  // a ramp before the clock starts is first contact, not a new program
}

TEST(PassLearning, TheTableIsBounded) {
  Pass p;
  p.dev_mm = 3;  // a 3 mm wave: the loop saturates nothing here, the table must
  p.c.limit_mm = 0.5_q16;
  for (int i = 0; i < 8; ++i) (void)p.run();
  for (std::uint16_t b = p.s.valid_lo; b < p.s.valid_hi; ++b) CHECK(!(0.5_q16 < bf::fx::abs(p.s.table[b])));
}

TEST(PassLearning, AHeldCycleIsCaughtUpAtTheNext) {
  const PassLearningConfig c = every_cycle_whole_gain();
  PassLearningState s{};
  // Learn z = n * 0.01 mm: the smoothed ramp is the ramp.
  begin_pass(s);
  for (int n = 0; n < 20; ++n) (void)step(c, s, true, 0.01_q16, true);
  end_pass(s, true);
  begin_pass(s);
  q16 sent{};
  for (int n = 0; n < 10; ++n) sent += step(c, s, true, q16{}, n % 3 != 1);
  // ff(9) - ff(0) in all, whatever the held cycles.
  LONGS_EQUAL((s.table[9] - s.table[0]).raw(), sent.raw());
  DOUBLES_EQUAL(0.09, sent.to_double(), 0.005);
}

TEST(PassLearning, Validation) {
  PassLearningConfig c{};
  CHECK(valid(c));
  c.gain = 1.5_q16;
  CHECK_FALSE(valid(c));
  c = PassLearningConfig{};
  c.bin_cycles = 0;
  CHECK_FALSE(valid(c));
  c = PassLearningConfig{};
  c.limit_mm = q16{};
  CHECK_FALSE(valid(c));
  c = PassLearningConfig{};
  c.limit_mm = 6_q16;
  CHECK_FALSE(valid(c));
}

TEST(PassLearning, APassLongerThanTheTableHoldsItsLastPoint) {
  const PassLearningConfig c = every_cycle_whole_gain();
  PassLearningState s{};
  const int n = kPassBins + 500;
  begin_pass(s);
  for (int i = 0; i < n; ++i) (void)step(c, s, true, 0.001_q16, true);
  end_pass(s, true);
  CHECK(s.valid_hi <= kPassBins);
  const q16 last = s.table[s.valid_hi - 1u];
  begin_pass(s);
  q16 sent{};
  for (int i = 0; i < n; ++i) sent += step(c, s, true, q16{}, true);
  // what was sent in all is the learnt path from its first to its last point, then held
  LONGS_EQUAL((last - s.table[0]).raw(), sent.raw());
}
