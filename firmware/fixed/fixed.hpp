// Saturating binary fixed point on int32.
//
// Fixed<F> holds value = raw / 2^F in an int32 (format Q(31-F).F, sign included):
//   q16 = Fixed<16>: Q15.16, range [-32768, 32768), resolution 1.53e-5 — forces (N), gains, positions (mm).
//   q30 = Fixed<30>: Q1.30,  range [-2, 2),         resolution 9.3e-10 — sines, cosines, rotation matrices.
//
// Rules every operation follows (tested at each edge in fixed_test.cpp):
//   * saturate, never wrap: a result beyond the range becomes max() or min();
//   * round to nearest, ties away from zero (symmetric, so a sign flip never biases a filter);
//   * division by zero saturates toward the dividend's sign (0/0 = 0);
//   * literals convert at compile time (consteval): `q16::lit(0.35)`, or `0.35_q16`, out-of-range
//     literals do not compile. No float in the hot path; to_double() is for host-side display.
#pragma once

#include <compare>
#include <cstdint>
#include <limits>
#include <type_traits>

namespace bf::fx {

namespace detail {
// Not constexpr: calling it from a consteval literal makes an out-of-range literal a compile error.
inline void literal_out_of_range() {}
// Written for the Cortex-M7's code: "fits" is one compare of the high word with the low word's sign
// (the common case falls through), instead of two 64-bit compares. (Not `int64_t{lo} == v`: from
// that GCC 12 concludes the result IS v and multiplies it later as a 64-bit value, 64 x 64.)
constexpr std::int32_t sat32(std::int64_t v) {
  const auto lo = static_cast<std::int32_t>(v);
  const auto hi = static_cast<std::int32_t>(v >> 32);
  if (hi == (lo >> 31)) [[likely]] return lo;
  return hi < 0 ? std::numeric_limits<std::int32_t>::min() : std::numeric_limits<std::int32_t>::max();
}
// a * b as int64 (umul64: unsigned) and acc + a * b. On the Cortex-M (Thumb-2 with the DSP
// extension) each is one SMULL / UMULL / SMLAL; GCC 12 often emits a 64 x 64 multiply instead (sign
// words, MUL, MLA, UMULL: 4-5 instructions) when a widened operand is used more than once, so the
// target gets the instruction by name. Compile-time evaluation and every other machine take the
// plain expression; both are the exact product, so results are identical everywhere
// (fixed_test.cpp compares them, the golden vectors compare host and target).
constexpr std::int64_t mul64(std::int32_t a, std::int32_t b) {
#if defined(__ARM_ARCH_7EM__) || defined(__ARM_ARCH_8M_MAIN__)
  if (!std::is_constant_evaluated()) {
    std::uint32_t lo = 0;
    std::int32_t hi = 0;
    asm("smull %0, %1, %2, %3" : "=r"(lo), "=r"(hi) : "r"(a), "r"(b));
    return static_cast<std::int64_t>((static_cast<std::uint64_t>(static_cast<std::uint32_t>(hi)) << 32) | lo);
  }
#endif
  return std::int64_t{a} * b;
}
constexpr std::uint64_t umul64(std::uint32_t a, std::uint32_t b) {
#if defined(__ARM_ARCH_7EM__) || defined(__ARM_ARCH_8M_MAIN__)
  if (!std::is_constant_evaluated()) {
    std::uint32_t lo = 0, hi = 0;
    asm("umull %0, %1, %2, %3" : "=r"(lo), "=r"(hi) : "r"(a), "r"(b));
    return (std::uint64_t{hi} << 32) | lo;
  }
#endif
  return std::uint64_t{a} * b;
}
constexpr std::int64_t mac64(std::int64_t acc, std::int32_t a, std::int32_t b) {
#if defined(__ARM_ARCH_7EM__) || defined(__ARM_ARCH_8M_MAIN__)
  if (!std::is_constant_evaluated()) {
    auto lo = static_cast<std::uint32_t>(acc);
    auto hi = static_cast<std::int32_t>(acc >> 32);
    asm("smlal %0, %1, %2, %3" : "+r"(lo), "+r"(hi) : "r"(a), "r"(b));
    return static_cast<std::int64_t>((static_cast<std::uint64_t>(static_cast<std::uint32_t>(hi)) << 32) | lo);
  }
#endif
  return acc + std::int64_t{a} * b;
}
// v / 2^s rounded to nearest, ties away from zero; s in [1, 62]; v + 2^(s-1) must not overflow.
// Branch-free form of  v >= 0 ? (v + half) >> s : -((-v + half) >> s):  for v < 0,
// floor((v + half - 1) / 2^s) is the same value (fixed_test.cpp checks both forms agree), and
// v >> 63 is that -1 (0 for v >= 0). Arithmetic right shift of a negative value is defined in C++20.
constexpr std::int64_t shr_round(std::int64_t v, int s) {
  const std::int64_t half = std::int64_t{1} << (s - 1);
  return (v + half + (v >> 63)) >> s;
}
// n / d rounded to nearest, ties away from zero; d != 0, |n| < 2^62.
constexpr std::int64_t div_round(std::int64_t n, std::int64_t d) {
  const bool neg = (n < 0) != (d < 0);
  const std::uint64_t un = n < 0 ? static_cast<std::uint64_t>(-n) : static_cast<std::uint64_t>(n);
  const std::uint64_t ud = d < 0 ? static_cast<std::uint64_t>(-d) : static_cast<std::uint64_t>(d);
  const std::uint64_t q = (un + ud / 2) / ud;
  return neg ? -static_cast<std::int64_t>(q) : static_cast<std::int64_t>(q);
}
}  // namespace detail

template <int F>
class Fixed {
  static_assert(F >= 1 && F <= 30, "fraction bits must leave a sign and at least one integer bit");

 public:
  static constexpr int frac_bits = F;
  static constexpr std::int32_t one_raw = std::int32_t{1} << F;

  constexpr Fixed() = default;

  static constexpr Fixed from_raw(std::int32_t r) { return Fixed(r, RawTag{}); }
  static constexpr Fixed max() { return from_raw(std::numeric_limits<std::int32_t>::max()); }
  static constexpr Fixed min() { return from_raw(std::numeric_limits<std::int32_t>::min()); }
  static constexpr Fixed zero() { return from_raw(0); }
  static constexpr Fixed one() requires(F <= 30) { return from_raw(one_raw); }

  // Integer to fixed, saturating.
  static constexpr Fixed from_int(std::int32_t i) { return from_raw(detail::sat32(std::int64_t{i} << F)); }

  // Compile-time decimal literal; rounds to nearest, refuses out-of-range values.
  static consteval Fixed lit(long double v) {
    const long double scaled = v * static_cast<long double>(one_raw);
    if (scaled >= 2147483647.5L || scaled < -2147483648.5L) detail::literal_out_of_range();
    return from_raw(static_cast<std::int32_t>(scaled >= 0 ? scaled + 0.5L : scaled - 0.5L));
  }

  // Ratio num/den (integers) rounded to nearest, saturating: how decimals from text are converted
  // exactly (e.g. "0.35" -> ratio(35, 100)) without floating point.
  static constexpr Fixed ratio(std::int64_t num, std::int64_t den) {
    if (den == 0) return num > 0 ? max() : (num < 0 ? min() : zero());
    // |num| << F must fit in 62 bits for the one-division path; a larger numerator with a
    // denominator as large (many decimal digits) still has a small quotient: long division.
    constexpr std::int64_t lim = (std::int64_t{1} << (62 - F));
    if (num >= lim || num <= -lim) return ratio_long(num, den);
    return from_raw(detail::sat32(detail::div_round(num * (std::int64_t{1} << F), den)));
  }

  // Host-side conversion for display and tests; never call on the hot path.
  constexpr double to_double() const { return static_cast<double>(raw_) / static_cast<double>(one_raw); }
  // Host-side conversion for emulators and tools, rounding to nearest and saturating.
  static constexpr Fixed from_double(double v) {
    const double s = v * static_cast<double>(one_raw);
    if (!(s == s)) return zero();  // NaN
    if (s >= 2147483647.0) return max();
    if (s <= -2147483648.0) return min();
    return from_raw(static_cast<std::int32_t>(s >= 0 ? s + 0.5 : s - 0.5));
  }

  constexpr std::int32_t raw() const { return raw_; }
  // Nearest integer, ties away from zero.
  constexpr std::int32_t round_to_int() const { return static_cast<std::int32_t>(detail::shr_round(raw_, F)); }

  // Change of format with rounding and saturation.
  template <int G>
  constexpr Fixed<G> to() const {
    if constexpr (G >= F) return Fixed<G>::from_raw(detail::sat32(std::int64_t{raw_} << (G - F)));
    else return Fixed<G>::from_raw(detail::sat32(detail::shr_round(raw_, F - G)));
  }

  // Overflow of a sum needs operands of one sign (the result saturates toward it), of a difference
  // operands of opposite signs (toward a's). 32-bit adds with an overflow test: the same values as
  // sat32 of the 64-bit sum, and the compiler keeps the result a plain int32 (a 64-bit sum made
  // GCC carry the high word into later products as 64 x 64 multiplies on the Cortex-M7).
  friend constexpr Fixed operator+(Fixed a, Fixed b) {
    std::int32_t r = 0;
    if (__builtin_add_overflow(a.raw_, b.raw_, &r)) [[unlikely]] return b.raw_ < 0 ? min() : max();
    return from_raw(r);
  }
  friend constexpr Fixed operator-(Fixed a, Fixed b) {
    std::int32_t r = 0;
    if (__builtin_sub_overflow(a.raw_, b.raw_, &r)) [[unlikely]] return a.raw_ < 0 ? min() : max();
    return from_raw(r);
  }
  friend constexpr Fixed operator-(Fixed a) { return from_raw(detail::sat32(-std::int64_t{a.raw_})); }
  friend constexpr Fixed operator*(Fixed a, Fixed b) {
    return from_raw(detail::sat32(detail::shr_round(detail::mul64(a.raw_, b.raw_), F)));
  }
  friend constexpr Fixed operator/(Fixed a, Fixed b) {
    if (b.raw_ == 0) return a.raw_ > 0 ? max() : (a.raw_ < 0 ? min() : zero());
    return from_raw(detail::sat32(detail::div_round(std::int64_t{a.raw_} * one_raw, b.raw_)));
  }
  // Scaling by an integer, saturating.
  friend constexpr Fixed operator*(Fixed a, std::int32_t k) { return from_raw(detail::sat32(std::int64_t{a.raw_} * k)); }

  constexpr Fixed& operator+=(Fixed b) { return *this = *this + b; }
  constexpr Fixed& operator-=(Fixed b) { return *this = *this - b; }
  constexpr Fixed& operator*=(Fixed b) { return *this = *this * b; }

  friend constexpr bool operator==(Fixed a, Fixed b) = default;
  friend constexpr auto operator<=>(Fixed a, Fixed b) { return a.raw_ <=> b.raw_; }

 private:
  struct RawTag {};
  constexpr Fixed(std::int32_t r, RawTag) : raw_(r) {}
  std::int32_t raw_ = 0;

  // num/den for any int64 operands: integer part, then F+1 fraction bits by shift-and-subtract;
  // the last bit rounds half away from zero (on the magnitude).
  static constexpr Fixed ratio_long(std::int64_t num, std::int64_t den) {
    const bool neg = (num < 0) != (den < 0);
    const std::uint64_t un = num < 0 ? 0 - static_cast<std::uint64_t>(num) : static_cast<std::uint64_t>(num);
    const std::uint64_t ud = den < 0 ? 0 - static_cast<std::uint64_t>(den) : static_cast<std::uint64_t>(den);
    const std::uint64_t ip = un / ud;
    if (ip >= (std::uint64_t{1} << (31 - F))) return neg ? min() : max();
    std::uint64_t rem = un % ud, q = ip;
    for (int i = 0; i <= F; ++i) {  // rem < ud <= 2^63, so 2*rem fits
      const bool bit = rem >= ud - rem;
      rem = bit ? rem - (ud - rem) : 2 * rem;
      q = 2 * q + (bit ? 1u : 0u);
    }
    q = (q + 1) >> 1;  // q now has F fraction bits, rounded
    const std::int64_t m = static_cast<std::int64_t>(q);
    return from_raw(detail::sat32(neg ? -m : m));
  }
};

using q16 = Fixed<16>;
using q30 = Fixed<30>;

// Mixed product: a (any format) times a Q1.30 factor (sine, cosine, rotation entry), result in a's format.
template <int F>
constexpr Fixed<F> mul(Fixed<F> a, q30 b) {
  return Fixed<F>::from_raw(detail::sat32(detail::shr_round(detail::mul64(a.raw(), b.raw()), 30)));
}

template <int F>
constexpr Fixed<F> abs(Fixed<F> a) { return a.raw() < 0 ? -a : a; }
template <int F>
constexpr Fixed<F> clamp(Fixed<F> v, Fixed<F> lo, Fixed<F> hi) { return v < lo ? lo : (hi < v ? hi : v); }
template <int F>
constexpr Fixed<F> min_of(Fixed<F> a, Fixed<F> b) { return b < a ? b : a; }
template <int F>
constexpr Fixed<F> max_of(Fixed<F> a, Fixed<F> b) { return a < b ? b : a; }

// Multiply-accumulate in 64 bits with one rounding at the end: sum_i a_i*b_i, a in Q.F, b in Q.G,
// result in Q.F. For dot products (matrix rows, filters) where per-term rounding would add error.
// The caller keeps the sum inside int64 (|sum| < 2^63): each product is at most 2^62 in magnitude,
// so two full-scale Q.F x Q.F terms can already overflow; with |b| <= 1 in Q1.30 (rotation rows) a
// product is at most 2^61 and three full-scale terms are safe.
template <int F, int G = F>
class Accumulator {
 public:
  constexpr void add(Fixed<F> a, Fixed<G> b) { acc_ = detail::mac64(acc_, a.raw(), b.raw()); }
  constexpr Fixed<F> result() const { return Fixed<F>::from_raw(detail::sat32(detail::shr_round(acc_, G))); }

 private:
  std::int64_t acc_ = 0;
};

namespace literals {
consteval q16 operator""_q16(long double v) { return q16::lit(v); }
consteval q16 operator""_q16(unsigned long long v) { return q16::lit(static_cast<long double>(v)); }
consteval q30 operator""_q30(long double v) { return q30::lit(v); }
}  // namespace literals

}  // namespace bf::fx
