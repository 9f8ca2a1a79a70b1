// IEEE 754 binary32 decode (ati_float32.hpp): bit patterns written out by hand from the format
// (sign | 8-bit biased exponent | 23-bit fraction), every special class, rounding ties, saturation,
// and a sweep of pseudo-random finite patterns against the double value of the same bits.
#include <bit>
#include <cmath>
#include <cstdint>

#include "firmware/sensing/ati_float32.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf::sensing;
using bf::fx::q16;
using bf::fx::q30;

TEST_GROUP(AtiFloat32){};

TEST(AtiFloat32, DecodesNormalNumbersExactly) {
  // 1.0 = 0 01111111 000...: mantissa 2^23, exponent -23.
  Float32Parts p = decode_float32(0x3F800000u);
  CHECK(p.kind == Float32Kind::Finite);
  CHECK_FALSE(p.negative);
  UNSIGNED_LONGS_EQUAL(0x800000u, p.mantissa);
  LONGS_EQUAL(-23, p.exponent);
  // -2.5 = 1 10000000 0100...: 1.25 * 2^1 -> mantissa 0xA00000, exponent -22.
  p = decode_float32(0xC0200000u);
  CHECK(p.negative);
  UNSIGNED_LONGS_EQUAL(0xA00000u, p.mantissa);
  LONGS_EQUAL(-22, p.exponent);
}

TEST(AtiFloat32, SpecialClasses) {
  CHECK(decode_float32(0x00000000u).kind == Float32Kind::Zero);
  CHECK(decode_float32(0x80000000u).kind == Float32Kind::Zero);
  CHECK(decode_float32(0x7F800000u).kind == Float32Kind::Infinite);
  CHECK(decode_float32(0xFF800000u).kind == Float32Kind::Infinite);
  CHECK(decode_float32(0x7FC00000u).kind == Float32Kind::NaN);
  CHECK(decode_float32(0x7F800001u).kind == Float32Kind::NaN);
  // Smallest subnormal: 2^-149.
  const Float32Parts p = decode_float32(0x00000001u);
  CHECK(p.kind == Float32Kind::Finite);
  UNSIGNED_LONGS_EQUAL(1u, p.mantissa);
  LONGS_EQUAL(-149, p.exponent);
}

TEST(AtiFloat32, ToFixedRoundsToNearestTiesAway) {
  q16 v;
  CHECK(float32_to_fixed(0x3F800000u, v));  // 1.0
  LONGS_EQUAL(65536, v.raw());
  CHECK(float32_to_fixed(0x3DCCCCCDu, v));  // 0.100000001490116 * 65536 = 6553.6001 -> 6554
  LONGS_EQUAL(6554, v.raw());
  CHECK(float32_to_fixed(0x37000000u, v));  // 2^-17 = exactly half a Q16 LSB -> 1
  LONGS_EQUAL(1, v.raw());
  CHECK(float32_to_fixed(0xB7000000u, v));  // -2^-17 -> -1 (symmetric)
  LONGS_EQUAL(-1, v.raw());
  CHECK(float32_to_fixed(0x36800000u, v));  // 2^-18 = quarter LSB -> 0
  LONGS_EQUAL(0, v.raw());
  CHECK(float32_to_fixed(0x37400000u, v));  // 1.5 * 2^-17 = 0.75 LSB -> 1
  LONGS_EQUAL(1, v.raw());
  CHECK(float32_to_fixed(0x00000001u, v));  // subnormal -> 0
  LONGS_EQUAL(0, v.raw());
}

TEST(AtiFloat32, ToFixedSaturatesAndFlagsNonFinite) {
  q16 v;
  CHECK(float32_to_fixed(0x47C35000u, v));  // 100000.0 > 32768
  LONGS_EQUAL(q16::max().raw(), v.raw());
  CHECK(float32_to_fixed(0xC7000000u, v));  // -32768.0 is exactly min()
  LONGS_EQUAL(q16::min().raw(), v.raw());
  CHECK(float32_to_fixed(0x7F7FFFFFu, v));  // FLT_MAX
  LONGS_EQUAL(q16::max().raw(), v.raw());
  CHECK_FALSE(float32_to_fixed(0xFF800000u, v));  // -inf
  LONGS_EQUAL(q16::min().raw(), v.raw());
  CHECK_FALSE(float32_to_fixed(0x7FC00000u, v));  // NaN
  LONGS_EQUAL(0, v.raw());
}

TEST(AtiFloat32, SweepAgainstDouble) {
  std::uint64_t s = 0x243F6A8885A308D3ull;
  double worst = 0.0;
  for (int i = 0; i < 20000; ++i) {
    s ^= s >> 12;
    s ^= s << 25;
    s ^= s >> 27;
    const auto r = static_cast<std::uint32_t>((s * 2685821657736338717ull) >> 32);
    // Exponents 2^-30 .. 2^16: the interesting range for Q30 and Q16 both.
    const std::uint32_t bits = (r & 0x807FFFFFu) | ((97u + (r >> 23) % 47u) << 23);
    const double exact = static_cast<double>(std::bit_cast<float>(bits));
    q16 a;
    q30 b;
    CHECK(float32_to_fixed(bits, a));
    CHECK(float32_to_fixed(bits, b));
    const double ea = exact * 65536.0;
    if (std::fabs(ea) < 2147483647.0) {
      const double err = std::fabs(static_cast<double>(a.raw()) - ea);
      worst = err > worst ? err : worst;
      CHECK(err <= 0.5);
    }
    const double eb = exact * 1073741824.0;
    if (std::fabs(eb) < 2147483647.0) CHECK(std::fabs(static_cast<double>(b.raw()) - eb) <= 0.5);
    else CHECK(b == (exact > 0 ? q30::max() : q30::min()));
  }
  CHECK(worst <= 0.5);
}

TEST(AtiFloat32, BigEndianLoads) {
  const std::uint8_t b[4] = {0x3F, 0x80, 0x00, 0x01};
  UNSIGNED_LONGS_EQUAL(0x3F800001u, load_be32(b));
  UNSIGNED_LONGS_EQUAL(0x3F80u, load_be16(b));
  const std::uint8_t n[2] = {0x80, 0x00};
  LONGS_EQUAL(-32768, load_be_i16(n));
  const std::uint8_t m[2] = {0xFF, 0xFE};
  LONGS_EQUAL(-2, load_be_i16(m));
}
