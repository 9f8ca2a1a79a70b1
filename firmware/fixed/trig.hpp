// Fixed-point sine and cosine of an angle in degrees.
//
// Input: degrees in Q15.16 (any value in its range; wrapped exactly, by integer modulo of
// 360 * 2^16, so 32767 deg and -32768 deg are as accurate as 0 deg).
// Output: Q1.30 in [-1, 1].
//
// Method: a 1-degree table of sin(k deg), computed at compile time (the quarter wave k = 0..90,
// and from it sin k for k = 0..270 so that cos k = sin(k + 90) needs no quadrant switch), and the
// angle addition formula for the remaining fraction d in [0, 1) deg:
//   sin(k + d) = sin k * cos d + cos k * sin d,   cos(k + d) = cos k * cos d - sin k * sin d,
// with sin d = d - d^3/6 and cos d = 1 - d^2/2 + d^4/24 (truncation below 1.3e-11 for
// d < pi/180). The tables cost 362 words; a call costs three UMULLs for the powers, two divisions
// by constants (multiplies) and four SMULL/SMLALs, all in 32-bit intermediates: 92 Cortex-M7
// instructions (docs/mcu.md). Error budget: table entries round to half an LSB (4.7e-10), the products and the
// series add a few more LSB. The stated bound kTrigMaxError = 3e-9 holds for every input: an
// exhaustive run over every Q15.16 angle of two turns (the wrap is exact, so that is all of them)
// measured 2.22e-9 = 2.4 LSB (`beltforce calib --fixed-check 1` prints it); trig_test.cpp checks
// the bound on a dense grid, at the table seams,
// over random raws of the whole range, and exact 0/+-1 at the quadrant points.
// sin(-a) = -sin(a) and cos(-a) = cos(a) bit-exactly (no sign-dependent bias).
#pragma once

#include "firmware/fixed/fixed.hpp"

namespace bf::fx {

struct SinCos {
  q30 sin;
  q30 cos;
};

// Stated maximum absolute error of sin/cos against the exact value of the (q16) input angle.
inline constexpr double kTrigMaxError = 3e-9;

SinCos sincos_deg(q16 deg);
inline q30 sin_deg(q16 deg) { return sincos_deg(deg).sin; }
inline q30 cos_deg(q16 deg) { return sincos_deg(deg).cos; }

}  // namespace bf::fx
