#include "firmware/sensing/biquad.hpp"

#include <cmath>

namespace bf::sensing {

namespace {
constexpr std::int64_t kOne = std::int64_t{1} << 29;

std::int32_t round_q29(double v) { return static_cast<std::int32_t>(std::llround(v * static_cast<double>(kOne))); }
}  // namespace

bool biquad_stable(const BiquadCoeffs& c) {
  const std::int64_t a1 = c.a1.raw(), a2 = c.a2.raw();
  const std::int64_t abs_a1 = a1 < 0 ? -a1 : a1;
  return a2 < kOne && a2 > -kOne && abs_a1 < kOne + a2;
}

BiquadCoeffs design_butterworth_lowpass(double cutoff_hz, double sample_hz) {
  BiquadCoeffs c;
  if (!(sample_hz > 0.0) || !(cutoff_hz > 0.0)) return c;
  const double ratio = cutoff_hz / sample_hz;
  if (!(ratio >= kMinCutoffRatio && ratio <= kMaxCutoffRatio)) return c;
  constexpr double kPi = 3.14159265358979323846;
  constexpr double kSqrt2 = 1.41421356237309504880;
  const double k = std::tan(kPi * ratio);
  const double norm = 1.0 / (1.0 + kSqrt2 * k + k * k);
  c.a1 = q29::from_raw(round_q29(2.0 * (k * k - 1.0) * norm));
  c.a2 = q29::from_raw(round_q29((1.0 - kSqrt2 * k + k * k) * norm));
  // Numerator from the rounded denominator: b0 + b1 + b2 == 1 + a1 + a2 exactly (unit DC gain).
  const std::int64_t sum = kOne + c.a1.raw() + c.a2.raw();
  const std::int64_t b0 = fx::detail::div_round(sum, 4);
  c.b0 = q29::from_raw(static_cast<std::int32_t>(b0));
  c.b2 = c.b0;
  c.b1 = q29::from_raw(static_cast<std::int32_t>(sum - 2 * b0));
  c.valid = biquad_stable(c);
  return c;
}

fx::q16 biquad_step(const BiquadCoeffs& c, BiquadState& s, fx::q16 x) {
  // Products are Q.45 (Q.16 samples times Q.29 coefficients). The residue term is the part of
  // a1*y1 + a2*y2 that rounding y1, y2 to Q.16 threw away (|a e| < 2^58, no overflow).
  const std::int64_t residue = fx::detail::shr_round(std::int64_t{c.a1.raw()} * s.e1 + std::int64_t{c.a2.raw()} * s.e2, 29);
  const std::int64_t acc = std::int64_t{c.b0.raw()} * x.raw() + std::int64_t{c.b1.raw()} * s.x1 +
                           std::int64_t{c.b2.raw()} * s.x2 - std::int64_t{c.a1.raw()} * s.y1 -
                           std::int64_t{c.a2.raw()} * s.y2 - residue;
  const std::int64_t y = fx::detail::shr_round(acc, 29);
  const std::int32_t y32 = fx::detail::sat32(y);
  s.x2 = s.x1;
  s.x1 = x.raw();
  s.y2 = s.y1;
  s.y1 = y32;
  s.e2 = s.e1;
  // A clipped output carries no residue: the state is the clipped value.
  s.e1 = (y == y32) ? acc - y * kOne : 0;
  return fx::q16::from_raw(y32);
}

Wrench6 lowpass_step(WrenchLowpass& f, const Wrench6& w) {
  if (!f.coeffs.valid) return w;
  if (!f.primed) {
    for (std::size_t i = 0; i < 6; ++i) biquad_reset(f.state[i], w[i]);
    f.primed = true;
  }
  Wrench6 out;
  for (std::size_t i = 0; i < 6; ++i) out[i] = biquad_step(f.coeffs, f.state[i], w[i]);
  return out;
}

}  // namespace bf::sensing
