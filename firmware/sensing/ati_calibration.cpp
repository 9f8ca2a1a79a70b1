#include "firmware/sensing/ati_calibration.hpp"

namespace bf::sensing::ati {

namespace detail {

bool scaled_ratio(std::uint64_t x, int sh, std::uint64_t d, std::uint64_t limit, std::uint64_t& out) {
  std::uint64_t q = x / d;
  std::uint64_t r = x % d;
  if (sh < 0) {
    // round((q + r/d) / 2^k) == (q + 2^(k-1)) >> k exactly, since q + 2^(k-1) is an integer.
    const int k = -sh;
    out = k > 62 ? 0u : (q + (std::uint64_t{1} << (k - 1))) >> k;
    return out < limit;
  }
  if (q >= limit) return false;
  for (int i = 0; i < sh; ++i) {  // long division, one quotient bit per step
    q <<= 1;
    r <<= 1;  // r < d < 2^63: no overflow
    if (r >= d) {
      ++q;
      r -= d;
    }
    if (q >= limit) return false;
  }
  if (r >= d - r) ++q;  // round to nearest, ties away from zero (magnitudes)
  out = q;
  return out < limit;
}

}  // namespace detail

namespace {

constexpr int kMinShift = 9;   // the output shift shift_i + 8 - 16 must be >= 1
constexpr int kMaxShift = 60;  // keeps every intermediate shift below 63
constexpr std::uint64_t kLimit = std::uint64_t{1} << 30;

struct Entry {
  bool negative = false;
  std::uint64_t x = 0;  // mantissa * unit numerator (< 2^24 * 2^33)
  int exponent = 0;
};

}  // namespace

CalibrationError prepare_calibration(const RawCalibration& raw, Calibration& out) {
  out = Calibration{};
  if (raw.counts.force == 0 || raw.counts.torque == 0) return CalibrationError::ZeroCounts;
  const UnitFactor fu = force_unit_to_newton(raw.units.force);
  const UnitFactor tu = torque_unit_to_newton_metre(raw.units.torque);
  if (fu.den == 0 || tu.den == 0) return CalibrationError::UnknownUnit;

  for (std::size_t i = 0; i < 6; ++i) {
    const bool force_row = i < 3;
    const UnitFactor u = force_row ? fu : tu;
    const std::uint64_t d = std::uint64_t{force_row ? raw.counts.force : raw.counts.torque} * u.den;
    std::array<Entry, 6> e{};
    for (std::size_t j = 0; j < 6; ++j) {
      const Float32Parts p = decode_float32(raw.matrix_bits[i][j]);
      if (p.kind == Float32Kind::NaN || p.kind == Float32Kind::Infinite) return CalibrationError::NotFinite;
      e[j] = Entry{p.negative, std::uint64_t{p.mantissa} * u.num, p.exponent};
    }
    // The largest row exponent at which every entry fits below 2^30.
    int s = kMaxShift;
    std::array<std::uint64_t, 6> mag{};
    for (; s >= kMinShift; --s) {
      bool fits = true;
      for (std::size_t j = 0; j < 6 && fits; ++j) fits = detail::scaled_ratio(e[j].x, e[j].exponent + s, d, kLimit, mag[j]);
      if (fits) break;
    }
    if (s < kMinShift) return CalibrationError::OutOfRange;
    // Full scale must stay inside Q15.16: |sg - bias| <= 65535 counts on every gage (a bias within
    // the gage range) gives |F_i| <= sum_j |K_ij| * 65535 < 32768, i.e. sum_j |k_ij| * 65535 <
    // 2^(shift + 15). A row that could saturate the output is a broken calibration: a sample at
    // the limit would otherwise be delivered as trusted (found by tests/fuzz/fuzz_ati_driver).
    std::uint64_t row_sum = 0;
    for (std::size_t j = 0; j < 6; ++j) row_sum += mag[j];
    if (s + 15 < 63 && row_sum * 65535u >= (std::uint64_t{1} << (s + 15))) return CalibrationError::OutOfRange;
    for (std::size_t j = 0; j < 6; ++j) {
      const auto m = static_cast<std::int32_t>(mag[j]);
      out.k[i][j] = e[j].negative ? -m : m;
    }
    out.shift[i] = static_cast<std::uint8_t>(s);
  }
  out.valid = true;
  return CalibrationError::None;
}

Wrench6 gages_to_wrench(const Calibration& cal, const RawGages& g, const GageBias& bias) {
  // |d| < 2^25 fits int32, so each product is one 32x32->64 multiply-accumulate (SMLAL on the M7).
  // A bias inside the gage range (BiasCapture, set_bias) keeps |d| <= 2^24; an absurd one is
  // clamped at 2^25 so the dot product below can never overflow int64.
  constexpr std::int64_t kDMax = std::int64_t{1} << 25;
  std::array<std::int32_t, 6> d{};
  for (std::size_t j = 0; j < 6; ++j) {
    const std::int64_t v = std::int64_t{g[j]} * (std::int64_t{1} << kBiasFracBits) - bias.q8[j];
    d[j] = static_cast<std::int32_t>(v > kDMax ? kDMax : (v < -kDMax ? -kDMax : v));
  }
  Wrench6 w;
  for (std::size_t i = 0; i < 6; ++i) {
    std::int64_t acc = 0;
    for (std::size_t j = 0; j < 6; ++j) acc += std::int64_t{cal.k[i][j]} * std::int64_t{d[j]};
    const int out_shift = cal.shift[i] + kBiasFracBits - 16;
    w[i] = q16::from_raw(fx::detail::sat32(fx::detail::shr_round(acc, out_shift)));
  }
  return w;
}

}  // namespace bf::sensing::ati
