// Butterworth biquad (biquad.hpp) across many (cutoff, sample-rate) pairs: exact unit DC gain,
// stability, -3 dB at the cutoff, agreement with a double-precision filter running the same
// coefficients, settling onto a constant input exactly, and saturation at the Q15.16 limits.
#include <cmath>
#include <cstdint>

#include "firmware/sensing/biquad.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf::sensing;
using bf::fx::q16;

namespace {

constexpr double kPi = 3.14159265358979323846;

double d(q29 c) { return c.to_double(); }

double gain_at(const BiquadCoeffs& c, double ratio) {
  const double w = 2 * kPi * ratio;
  // |B(e^jw)| / |A(e^jw)|
  const double br = d(c.b0) + d(c.b1) * std::cos(w) + d(c.b2) * std::cos(2 * w);
  const double bi = -d(c.b1) * std::sin(w) - d(c.b2) * std::sin(2 * w);
  const double ar = 1 + d(c.a1) * std::cos(w) + d(c.a2) * std::cos(2 * w);
  const double ai = -d(c.a1) * std::sin(w) - d(c.a2) * std::sin(2 * w);
  return std::sqrt((br * br + bi * bi) / (ar * ar + ai * ai));
}

struct DoubleBiquad {
  double x1 = 0, x2 = 0, y1 = 0, y2 = 0;
  double step(const BiquadCoeffs& c, double x) {
    const double y = d(c.b0) * x + d(c.b1) * x1 + d(c.b2) * x2 - d(c.a1) * y1 - d(c.a2) * y2;
    x2 = x1;
    x1 = x;
    y2 = y1;
    y1 = y;
    return y;
  }
};

// Cutoff/sample-rate pairs: 100 Hz .. 8 kHz sampling, cutoffs from 1e-4 to 0.45 of it.
constexpr double kRates[] = {100.0, 250.0, 500.0, 1000.0, 2000.0, 3300.0, 4000.0, 8000.0};
constexpr double kRatios[] = {1e-4, 3e-4, 1e-3, 3e-3, 0.01, 0.02, 0.05, 0.1, 0.2, 0.3, 0.4, 0.45};

}  // namespace

TEST_GROUP(Biquad){};

TEST(Biquad, UnitDcGainExactAndStableEverywhere) {
  for (double fs : kRates)
    for (double r : kRatios) {
      const BiquadCoeffs c = design_butterworth_lowpass(r * fs, fs);
      CHECK(c.valid);
      CHECK(biquad_stable(c));
      // b0 + b1 + b2 == 1 + a1 + a2 in integers: DC gain exactly one.
      const std::int64_t sb = std::int64_t{c.b0.raw()} + c.b1.raw() + c.b2.raw();
      const std::int64_t sa = (std::int64_t{1} << 29) + c.a1.raw() + c.a2.raw();
      CHECK(sb == sa);
      CHECK(sa > 0);
    }
}

TEST(Biquad, MinusThreeDecibelsAtCutoff) {
  for (double fs : kRates)
    for (double r : kRatios) {
      if (r < 1e-3) continue;  // below, Q2.29 rounding of a1, a2 moves the corner by > 0.1 %
      const BiquadCoeffs c = design_butterworth_lowpass(r * fs, fs);
      DOUBLES_EQUAL(1.0 / std::sqrt(2.0), gain_at(c, r), 2e-3);
      CHECK(gain_at(c, r * 0.1) > 0.99);
      CHECK(gain_at(c, std::fmin(0.5, r * 4)) < 0.25);
    }
}

TEST(Biquad, RefusesOutOfRangeDesigns) {
  CHECK_FALSE(design_butterworth_lowpass(0.0, 1000.0).valid);
  CHECK_FALSE(design_butterworth_lowpass(-5.0, 1000.0).valid);
  CHECK_FALSE(design_butterworth_lowpass(10.0, 0.0).valid);
  CHECK_FALSE(design_butterworth_lowpass(500.0, 1000.0).valid);  // Nyquist
  CHECK_FALSE(design_butterworth_lowpass(451.0, 1000.0).valid);
  CHECK_FALSE(design_butterworth_lowpass(0.05, 1000.0).valid);   // 5e-5
  CHECK_FALSE(design_butterworth_lowpass(std::nan(""), 1000.0).valid);
  BiquadCoeffs bad;
  bad.a2 = q29::from_raw(1 << 29);  // pole on the unit circle
  CHECK_FALSE(biquad_stable(bad));
}

TEST(Biquad, ConstantInputSettlesExactly) {
  // Error feedback: no dead band, the output reaches the input bit for bit.
  const double pairs[][2] = {{1.0, 1000.0}, {0.1, 1000.0}, {30.0, 1000.0}, {400.0, 1000.0}, {5.0, 4000.0}};
  const std::int32_t inputs[] = {1, -1, 7, 65536 * 25 + 12345, -65536 * 290 - 3, 2147483000};
  for (const auto& p : pairs) {
    const BiquadCoeffs c = design_butterworth_lowpass(p[0], p[1]);
    CHECK(c.valid);
    for (std::int32_t in : inputs) {
      BiquadState s;
      const std::int32_t n = static_cast<std::int32_t>(40.0 * p[1] / p[0]) + 200;  // ~40 time constants
      q16 y;
      for (std::int32_t i = 0; i < n; ++i) y = biquad_step(c, s, q16::from_raw(in));
      LONGS_EQUAL(in, y.raw());
    }
  }
}

TEST(Biquad, MatchesDoubleFilterWithSameCoefficients) {
  // Step + ramp + pseudo-random force-like signal (+-300 N), all pairs; bound is in Q16 LSB.
  double worst = 0;
  for (double fs : kRates)
    for (double r : kRatios) {
      if (r < 1e-3) continue;  // these take too many samples to be interesting here; DC is covered above
      const BiquadCoeffs c = design_butterworth_lowpass(r * fs, fs);
      BiquadState s;
      DoubleBiquad ref;
      std::uint64_t rng = 12345;
      for (int i = 0; i < 4000; ++i) {
        rng = rng * 6364136223846793005ull + 1442695040888963407ull;
        const double noise = static_cast<double>(static_cast<std::int64_t>(rng >> 40) - (1ll << 23)) / (1 << 23);
        const double x = (i < 2000 ? 150.0 : -50.0 + 0.01 * i) + 20.0 * noise;
        const q16 xq = q16::from_double(x);
        const double y = biquad_step(c, s, xq).to_double();
        const double yr = ref.step(c, xq.to_double());
        const double err = std::fabs(y - yr) * 65536.0;
        worst = err > worst ? err : worst;
      }
    }
  // Residue feedback: only the final output rounding remains (0.5 LSB) plus a sliver of drift.
  CHECK(worst < 0.75);
}

TEST(Biquad, SaturatesAtTheLimitsNeverWraps) {
  for (double r : {0.01, 0.2, 0.45}) {
    const BiquadCoeffs c = design_butterworth_lowpass(r * 1000.0, 1000.0);
    BiquadState s;
    q16 y;
    // Full-scale steps and a full-scale square wave at Nyquist (worst ringing).
    for (int i = 0; i < 2000; ++i) {
      y = biquad_step(c, s, q16::max());
      CHECK(y.raw() >= 0);
    }
    LONGS_EQUAL(q16::max().raw(), y.raw());
    for (int i = 0; i < 2000; ++i) {
      y = biquad_step(c, s, q16::min());
      if (i > 50) CHECK(y.raw() < 0);
    }
    LONGS_EQUAL(q16::min().raw(), y.raw());
    for (int i = 0; i < 2000; ++i) {
      const q16 x = (i % 2) ? q16::max() : q16::min();
      y = biquad_step(c, s, x);
      CHECK(y.raw() >= q16::min().raw() && y.raw() <= q16::max().raw());
    }
    // And it recovers: back to an ordinary value.
    for (int i = 0; i < 5000; ++i) y = biquad_step(c, s, q16::from_int(10));
    LONGS_EQUAL(q16::from_int(10).raw(), y.raw());
  }
}

TEST(Biquad, ResetStartsAtSteadyState) {
  const BiquadCoeffs c = design_butterworth_lowpass(20.0, 1000.0);
  BiquadState s;
  biquad_reset(s, q16::from_int(-42));
  for (int i = 0; i < 100; ++i) LONGS_EQUAL(q16::from_int(-42).raw(), biquad_step(c, s, q16::from_int(-42)).raw());
}

TEST(Biquad, WrenchLowpassPrimesAndFiltersEachAxis) {
  WrenchLowpass f;
  f.coeffs = design_butterworth_lowpass(50.0, 1000.0);
  bf::Wrench6 w;
  for (std::size_t i = 0; i < 6; ++i) w[i] = q16::from_int(static_cast<std::int32_t>(10 * i) - 20);
  bf::Wrench6 y = lowpass_step(f, w);
  CHECK(y == w);  // primed at steady state
  bf::Wrench6 step = w;
  step[2] = q16::from_int(100);
  y = lowpass_step(f, step);
  CHECK(y[2] < q16::from_int(100));
  CHECK(y[2] > w[2]);
  CHECK(y[0] == w[0]);
  for (int k = 0; k < 500; ++k) y = lowpass_step(f, step);
  CHECK(y == step);
  WrenchLowpass off;  // no valid design: pass-through
  CHECK(lowpass_step(off, step) == step);
}
