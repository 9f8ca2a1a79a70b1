// Second-order Butterworth low-pass in fixed point, for the force signal at the sensor rate.
//
// Design (configuration time only): bilinear transform with pre-warping, K = tan(pi fc / fs),
//   b0 = b2 = K^2 / (1 + sqrt2 K + K^2), b1 = 2 b0,
//   a1 = 2 (K^2 - 1) / (1 + sqrt2 K + K^2), a2 = (1 - sqrt2 K + K^2) / (1 + sqrt2 K + K^2).
// This is the only place the firmware uses floating point: once, when a cutoff is configured
// (the Cortex-M7 has a double-precision FPU; nothing on the per-sample path touches it).
//
// Coefficients are Q2.29 (|a1| < 2 and b0+b1+b2 < 4 need two integer bits; with |x|, |y| < 2^31
// the five products stay below 7 * 2^60 < 2^63). After rounding, b0, b1, b2 are re-derived
// from the rounded a1, a2 so that b0+b1+b2 == 1+a1+a2 exactly: the DC gain is exactly 1 in the
// integer domain, not 1 +- quantisation error (the bug open-source drivers have shipped). The
// rounded poles are checked against the stability triangle |a2| < 1, |a1| < 1 + a2 in integers.
//
// Filtering: direct form I on Q15.16 samples, 64-bit accumulator (Q.45), outputs rounded to
// Q15.16. The rounding residues of the last two outputs are fed back through a1, a2 as well, so
// the recursion runs on the unrounded outputs: rounding no longer circulates in the feedback loop
// (whose gain near DC is ~1/(1+a1+a2), thousands for low cutoffs), there are no limit cycles or
// dead band, the output stays within ~0.5 LSB of an exact filter, and a constant input settles
// onto exactly that input. Outputs saturate to the Q15.16 range instead of wrapping.
#pragma once

#include <cstdint>

#include <array>

#include "firmware/common/types.hpp"
#include "firmware/fixed/fixed.hpp"

namespace bf::sensing {

using q29 = fx::Fixed<29>;

struct BiquadCoeffs {
  q29 b0{}, b1{}, b2{}, a1{}, a2{};  // y = b0 x + b1 x1 + b2 x2 - a1 y1 - a2 y2
  bool valid = false;
};

// Accepted design range: 1e-4 <= fc/fs <= 0.45 (below, coefficient quantisation dominates the
// pole positions; above, the bilinear warp leaves almost no attenuation). fs in Hz, fc in Hz.
inline constexpr double kMinCutoffRatio = 1e-4;
inline constexpr double kMaxCutoffRatio = 0.45;

// Returns coefficients with valid == false when (fc, fs) is out of range or the rounded poles
// would leave the unit circle.
BiquadCoeffs design_butterworth_lowpass(double cutoff_hz, double sample_hz);

// Integer stability check of rounded coefficients (Jury conditions for a 2nd-order denominator).
bool biquad_stable(const BiquadCoeffs& c);

struct BiquadState {
  std::int32_t x1 = 0, x2 = 0, y1 = 0, y2 = 0;  // Q15.16 raw
  std::int64_t e1 = 0, e2 = 0;                  // rounding residues of y1, y2, Q.45 (|e| <= 2^28)
};

// Start at steady state for a constant input v (no start-up transient from zero).
constexpr void biquad_reset(BiquadState& s, fx::q16 v) { s = BiquadState{v.raw(), v.raw(), v.raw(), v.raw(), 0, 0}; }

fx::q16 biquad_step(const BiquadCoeffs& c, BiquadState& s, fx::q16 x);

// Six channels with one design: the wrench at the sensor rate. The first sample primes every
// channel at steady state (no start-up transient from zero). Invalid coefficients pass the
// input through unfiltered, so a refused design never silences the sensor.
struct WrenchLowpass {
  BiquadCoeffs coeffs{};
  std::array<BiquadState, 6> state{};
  bool primed = false;
};
Wrench6 lowpass_step(WrenchLowpass& f, const Wrench6& w);

}  // namespace bf::sensing
