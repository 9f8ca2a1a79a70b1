// Exact decode of IEEE 754 binary32 bit patterns (the NETCANOEM sends its calibration matrix as
// big-endian float32) into integer parts and into fixed point, without any float arithmetic:
// the device needs no FPU for this, and the result is bit-identical on M7 and x86.
//
// A finite float32 is exactly  (-1)^s * mantissa * 2^exponent  with mantissa < 2^24 (the hidden
// bit restored for normal numbers; subnormals keep exponent -149). Conversions to Fixed<F> round
// to nearest, ties away from zero (the same rule as fixed.hpp) and saturate.
#pragma once

#include <cstdint>

#include "firmware/fixed/fixed.hpp"

namespace bf::sensing {

enum class Float32Kind : std::uint8_t { Zero, Finite, Infinite, NaN };

struct Float32Parts {
  Float32Kind kind = Float32Kind::Zero;
  bool negative = false;
  std::uint32_t mantissa = 0;  // < 2^24; 0 for Zero
  int exponent = 0;            // value = mantissa * 2^exponent
};

constexpr Float32Parts decode_float32(std::uint32_t bits) {
  Float32Parts p;
  p.negative = (bits >> 31) != 0;
  const std::uint32_t biased = (bits >> 23) & 0xFFu;
  const std::uint32_t frac = bits & 0x7FFFFFu;
  if (biased == 0xFFu) {
    p.kind = frac == 0 ? Float32Kind::Infinite : Float32Kind::NaN;
    return p;
  }
  if (biased == 0) {
    if (frac == 0) return p;  // +-0
    p.kind = Float32Kind::Finite;
    p.mantissa = frac;
    p.exponent = -149;  // subnormal: 0.frac * 2^-126 = frac * 2^-149
    return p;
  }
  p.kind = Float32Kind::Finite;
  p.mantissa = frac | 0x800000u;
  p.exponent = static_cast<int>(biased) - 150;  // 1.frac * 2^(biased-127) = mant * 2^(biased-150)
  return p;
}

// Float32 bits -> Fixed<F>, exact rounding, saturating. Returns false (out = 0) for NaN; +-Inf
// saturate and return false too, so a caller can reject a corrupt table.
template <int F>
constexpr bool float32_to_fixed(std::uint32_t bits, fx::Fixed<F>& out) {
  const Float32Parts p = decode_float32(bits);
  out = fx::Fixed<F>::zero();
  if (p.kind == Float32Kind::NaN) return false;
  if (p.kind == Float32Kind::Infinite) {
    out = p.negative ? fx::Fixed<F>::min() : fx::Fixed<F>::max();
    return false;
  }
  if (p.kind == Float32Kind::Zero) return true;
  const int shift = p.exponent + F;  // raw = mantissa * 2^shift
  std::int64_t mag = 0;
  if (shift >= 0) {
    // mantissa >= 1, so any shift above 31 overflows int32 anyway.
    mag = shift > 31 ? (std::int64_t{1} << 40) : (std::int64_t{p.mantissa} << shift);
  } else if (-shift <= 62) {
    mag = fx::detail::shr_round(std::int64_t{p.mantissa}, -shift);
  }
  out = fx::Fixed<F>::from_raw(fx::detail::sat32(p.negative ? -mag : mag));
  return true;
}

// Big-endian byte helpers for CAN payloads.
constexpr std::uint32_t load_be32(const std::uint8_t* b) {
  return (std::uint32_t{b[0]} << 24) | (std::uint32_t{b[1]} << 16) | (std::uint32_t{b[2]} << 8) | std::uint32_t{b[3]};
}
constexpr std::uint16_t load_be16(const std::uint8_t* b) {
  return static_cast<std::uint16_t>((std::uint32_t{b[0]} << 8) | std::uint32_t{b[1]});
}
constexpr std::int16_t load_be_i16(const std::uint8_t* b) {
  const std::uint16_t u = load_be16(b);
  return static_cast<std::int16_t>(u >= 0x8000u ? static_cast<std::int32_t>(u) - 0x10000 : static_cast<std::int32_t>(u));
}

}  // namespace bf::sensing
