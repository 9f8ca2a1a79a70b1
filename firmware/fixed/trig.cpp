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

// One degree of Q15.16 angle: 2^16 raw; a full turn: 360 * 2^16 raw (fits int32).
constexpr std::int32_t kTurnRaw32 = 360 << 16;

// Radians per raw unit of the fractional degree, scaled by 2^46: d_rad (Q1.30) = frac * k >> 32.
// pi/180 * 2^(30-16) * 2^32 = pi/180 * 2^46.
constexpr std::uint64_t kFracToRadQ46 =
    static_cast<std::uint64_t>(kPi / 180.0L * 70368744177664.0L + 0.5L);

constexpr std::int64_t one30 = std::int64_t{1} << 30;

// sin and cos of the integer degree k in [0, 360) from the quarter-wave table.
constexpr void table_sincos(std::int32_t k, std::int64_t& s, std::int64_t& c) {
  const std::int32_t quadrant = k / 90;
  const std::int32_t j = k % 90;
  const std::int64_t sj = kSinTable[static_cast<std::size_t>(j)];
  const std::int64_t cj = kSinTable[static_cast<std::size_t>(90 - j)];
  switch (quadrant) {
    case 0: s = sj; c = cj; break;
    case 1: s = cj; c = -sj; break;
    case 2: s = -sj; c = -cj; break;
    default: s = -cj; c = sj; break;
  }
}

constexpr std::int32_t clamp_unit(std::int64_t v) {
  if (v > one30) return static_cast<std::int32_t>(one30);
  if (v < -one30) return static_cast<std::int32_t>(-one30);
  return static_cast<std::int32_t>(v);
}

}  // namespace

SinCos sincos_deg(q16 deg) {
  // Exact wrap to [0, 360) deg; 32-bit arithmetic where the values allow it (a 64-bit division is
  // a library call on the Cortex-M7, a 32-bit one a single instruction).
  std::int32_t r = deg.raw() % kTurnRaw32;
  if (r < 0) r += kTurnRaw32;
  // Fold (180, 360) onto (0, 180) so that sin(-a) = -sin(a) and cos(-a) = cos(a) bit-exactly.
  const bool negate_sin = r > kTurnRaw32 / 2;
  if (negate_sin) r = kTurnRaw32 - r;
  const std::int32_t k = r >> 16;
  const auto frac = static_cast<std::uint32_t>(r & 0xFFFF);

  std::int64_t sk = 0, ck = 0;
  table_sincos(k, sk, ck);
  if (frac == 0) {
    if (negate_sin) sk = -sk;
    return {q30::from_raw(static_cast<std::int32_t>(sk)), q30::from_raw(static_cast<std::int32_t>(ck))};
  }

  // d in radians, Q1.30 (< 1.9e7 raw), and its powers: all non-negative, so rounding is + half.
  const std::uint64_t d = (frac * kFracToRadQ46 + (std::uint64_t{1} << 31)) >> 32;
  const std::uint64_t d2 = (d * d + (std::uint64_t{1} << 29)) >> 30;
  const auto d3 = static_cast<std::uint32_t>((d2 * d + (std::uint64_t{1} << 29)) >> 30);
  const auto d4 = static_cast<std::uint32_t>((d2 * d2 + (std::uint64_t{1} << 29)) >> 30);
  const auto sin_d = static_cast<std::int64_t>(d) - static_cast<std::int64_t>((d3 + 3u) / 6u);
  const std::int64_t cos_d =
      one30 - static_cast<std::int64_t>((d2 + 1u) >> 1) + static_cast<std::int64_t>((d4 + 12u) / 24u);

  std::int64_t s = detail::shr_round(sk * cos_d + ck * sin_d, 30);
  if (negate_sin) s = -s;
  const std::int64_t c = detail::shr_round(ck * cos_d - sk * sin_d, 30);
  return {q30::from_raw(clamp_unit(s)), q30::from_raw(clamp_unit(c))};
}

}  // namespace bf::fx
