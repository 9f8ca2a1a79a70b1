#include "firmware/fixed/trig.hpp"

#include <array>
#include <cstdint>

namespace bf::fx {
namespace {

// Compile-time sin(k deg) for k = 0..90 in Q1.30 by a Taylor series in long double (on the
// target long double is double: 1e-16, far below the 9.3e-10 LSB). Tiny angles are exact.
constexpr long double kPi = 3.14159265358979323846264338327950288L;

consteval long double sin_series(long double x) {
  long double term = x, sum = x;
  for (int n = 1; n < 30; ++n) {
    term *= -x * x / static_cast<long double>((2 * n) * (2 * n + 1));
    sum += term;
  }
  return sum;
}

consteval std::array<std::int32_t, 91> make_sin_table() {
  std::array<std::int32_t, 91> t{};
  for (int k = 0; k <= 90; ++k) {
    const long double s = sin_series(static_cast<long double>(k) * kPi / 180.0L) * 1073741824.0L;
    t[static_cast<std::size_t>(k)] = static_cast<std::int32_t>(s + 0.5L);
  }
  t[90] = std::int32_t{1} << 30;  // sin 90 = 1 exactly (the series is within 1e-16 of it anyway)
  return t;
}

constexpr std::array<std::int32_t, 91> kSinTable = make_sin_table();

// sin(k deg) for k = 0..270, derived from the quarter-wave table by the quadrant identities (so
// every value is bit-identical to the quarter-wave lookup): sin k = kSinHalf[k], cos k =
// kSinHalf[k + 90] for the folded k in [0, 180]. 1084 bytes of flash buy the quadrant switch
// out of the per-cycle path.
consteval std::array<std::int32_t, 271> make_sin_extended() {
  std::array<std::int32_t, 271> t{};
  for (std::size_t k = 0; k <= 270; ++k) {
    const std::size_t j = k % 90;
    switch (k / 90) {
      case 0: t[k] = kSinTable[j]; break;
      case 1: t[k] = kSinTable[90 - j]; break;
      case 2: t[k] = -kSinTable[j]; break;
      default: t[k] = -kSinTable[90]; break;  // k = 270
    }
  }
  return t;
}
constexpr std::array<std::int32_t, 271> kSinHalf = make_sin_extended();

// One degree of Q15.16 angle: 2^16 raw; a full turn: 360 * 2^16 raw (fits int32).
constexpr std::int32_t kTurnRaw32 = 360 << 16;

// Radians per raw unit of the fractional degree, scaled by 2^46: d_rad (Q1.30) = frac * k >> 32.
// pi/180 * 2^(30-16) * 2^32 = pi/180 * 2^46.
constexpr std::uint64_t kFracToRadQ46 =
    static_cast<std::uint64_t>(kPi / 180.0L * 70368744177664.0L + 0.5L);

constexpr std::int32_t one30 = std::int32_t{1} << 30;

// (a * b + 2^29) >> 30 for non-negative a, b: one UMULL (explicit: GCC 12 widened d^2 back to 64
// bits and multiplied 64 x 64).
constexpr std::uint32_t mul30(std::uint32_t a, std::uint32_t b) {
  return static_cast<std::uint32_t>((detail::umul64(a, b) + (std::uint32_t{1} << 29)) >> 30);
}

constexpr std::int32_t clamp_unit(std::int32_t v) { return v > one30 ? one30 : (v < -one30 ? -one30 : v); }

}  // namespace

SinCos sincos_deg(q16 deg) {
  // Exact wrap to [0, 360) deg in 32-bit arithmetic (a 64-bit division is a library call on the
  // Cortex-M7, a 32-bit one a single instruction).
  std::int32_t r = deg.raw() % kTurnRaw32;
  if (r < 0) r += kTurnRaw32;
  // Fold (180, 360) onto (0, 180) so that sin(-a) = -sin(a) and cos(-a) = cos(a) bit-exactly.
  const bool negate_sin = r > kTurnRaw32 / 2;
  if (negate_sin) r = kTurnRaw32 - r;
  const auto k = static_cast<std::size_t>(r >> 16);  // 0..180
  const auto frac = static_cast<std::uint32_t>(r & 0xFFFF);
  const std::int32_t sk = kSinHalf[k], ck = kSinHalf[k + 90];
  if (frac == 0) return {q30::from_raw(negate_sin ? -sk : sk), q30::from_raw(ck)};

  // d in radians, Q1.30 (< 1.9e7 < 2^25), and its powers: all non-negative, so rounding is + half.
  // Every intermediate fits 32 bits (d^2 < 2^20, d^3 < 2^15, d^4 < 2^10); the products are UMULLs.
  const auto d = static_cast<std::uint32_t>((frac * kFracToRadQ46 + (std::uint64_t{1} << 31)) >> 32);
  const std::uint32_t d2 = mul30(d, d);
  const std::uint32_t d3 = mul30(d2, d);
  const std::uint32_t d4 = mul30(d2, d2);
  const std::int32_t sin_d = static_cast<std::int32_t>(d) - static_cast<std::int32_t>((d3 + 3u) / 6u);
  const std::int32_t cos_d =
      one30 - static_cast<std::int32_t>((d2 + 1u) >> 1) + static_cast<std::int32_t>((d4 + 12u) / 24u);

  // |sk|, |ck| <= 2^30, 0 <= cos_d <= 2^30, 0 <= sin_d < 2^25: both sums and their rounded values are
  // within 2^30 + a few LSB, so the rounded value is an int32 and the clamp a 32-bit compare
  // (negating first is the same: the clamp is symmetric).
  auto s = static_cast<std::int32_t>(detail::shr_round(detail::mac64(detail::mul64(sk, cos_d), ck, sin_d), 30));
  const auto c = static_cast<std::int32_t>(detail::shr_round(detail::mac64(detail::mul64(ck, cos_d), -sk, sin_d), 30));
  if (negate_sin) s = -s;
  return {q30::from_raw(clamp_unit(s)), q30::from_raw(clamp_unit(c))};
}

}  // namespace bf::fx
