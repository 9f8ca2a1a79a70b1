// Start-up conversion of the board's float32 calibration and the per-sample gages -> wrench
// conversion (ati_calibration.hpp), against a double-precision reference of the manual's formula.
//
// Bound: one rounding of the Q15.16 output (0.5 LSB = 7.6e-6) plus the rounding of k_ij to
// >= 30 significant bits per row (relative 2^-30 of the row's largest term: < 1e-5 N at full
// scale); asserted as 1.5 LSB.
#include <bit>
#include <cmath>
#include <cstdint>

#include "firmware/sensing/ati_calibration.hpp"

#include <CppUTest/TestHarness.h>

using namespace bf::sensing;
using namespace bf::sensing::ati;

namespace {

// Mini45-like matrix (counts out per gage count; CpF = CpT = 1e6): ATI's hexapod pattern scaled
// so that each rated load (290, 290, 580 N; 10, 10, 10 N*m) needs ~20000 counts on its largest gage.
constexpr float kMini45[6][6] = {
    {9.49262f, 46.10383f, 120.017f, -7305.217f, -101.522f, 7216.798f},
    {-316.6307f, 9740.911f, 24.62427f, -4844.448f, 181.0819f, -4844.166f},
    {9710.324f, 189.593f, 9892.624f, 184.5277f, 9828.153f, 321.6107f},
    {-2.239367f, 88.73494f, -250.9291f, -41.58825f, 253.1285f, -46.027f},
    {332.4881f, -2.65246f, -173.1079f, 87.20542f, -167.2911f, -87.01929f},
    {2.354514f, -166.1743f, 2.943142f, -169.0722f, 4.256237f, -166.8988f},
};

RawCalibration mini45() {
  RawCalibration r;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) r.matrix_bits[i][j] = std::bit_cast<std::uint32_t>(kMini45[i][j]);
  return r;
}

double reference(const RawCalibration& r, const RawGages& g, const GageBias& b, int axis, double unit = 1.0) {
  const double cp = axis < 3 ? r.counts.force : r.counts.torque;
  double acc = 0;
  for (int j = 0; j < 6; ++j)
    acc += static_cast<double>(std::bit_cast<float>(r.matrix_bits[axis][j])) * (g[j] - b.q8[j] / 256.0);
  return acc * unit / cp;
}

struct Rng {
  std::uint64_t s = 0x9E3779B97F4A7C15ull;
  std::uint32_t next() {
    s ^= s >> 12;
    s ^= s << 25;
    s ^= s >> 27;
    return static_cast<std::uint32_t>((s * 2685821657736338717ull) >> 32);
  }
  std::int16_t gage() { return static_cast<std::int16_t>(static_cast<std::int32_t>(next() % 65536u) - 32768); }
};

}  // namespace

TEST_GROUP(AtiCalibration){};

TEST(AtiCalibration, ScaledRatioIsExact) {
  std::uint64_t q = 0;
  CHECK(detail::scaled_ratio(3, 0, 2, 100, q));  // 1.5 -> 2 (tie away)
  UNSIGNED_LONGS_EQUAL(2u, q);
  CHECK(detail::scaled_ratio(5, -2, 1, 100, q));  // 1.25 -> 1
  UNSIGNED_LONGS_EQUAL(1u, q);
  CHECK(detail::scaled_ratio(6, -2, 1, 100, q));  // 1.5 -> 2
  UNSIGNED_LONGS_EQUAL(2u, q);
  CHECK(detail::scaled_ratio(1, 40, 1000000, 1ull << 30, q));  // 2^40 / 1e6 = 1099511.6 -> 1099512
  UNSIGNED_LONGS_EQUAL(1099512u, q);
  CHECK_FALSE(detail::scaled_ratio(1, 40, 1, 1ull << 30, q));  // 2^40 does not fit
  CHECK(detail::scaled_ratio(123, -200, 7, 10, q));
  UNSIGNED_LONGS_EQUAL(0u, q);
}

TEST(AtiCalibration, Mini45MatchesDoubleReference) {
  const RawCalibration raw = mini45();
  Calibration cal;
  CHECK(prepare_calibration(raw, cal) == CalibrationError::None);
  CHECK(cal.valid);
  Rng rng;
  GageBias bias;
  for (int j = 0; j < 6; ++j) bias.q8[j] = static_cast<std::int32_t>(rng.next() % 200000u) - 100000;  // +-390 counts
  double worst = 0;
  for (int n = 0; n < 5000; ++n) {
    RawGages g;
    for (auto& x : g) x = rng.gage();
    const bf::Wrench6 w = gages_to_wrench(cal, g, bias);
    for (int i = 0; i < 6; ++i) {
      const double err = std::fabs(w[static_cast<std::size_t>(i)].to_double() - reference(raw, g, bias, i));
      worst = err > worst ? err : worst;
    }
  }
  CHECK(worst <= 1.5 / 65536.0);
}

TEST(AtiCalibration, PureLoadsComeOutOnTheirAxis) {
  // Gages for +290 N Fx computed offline from the inverse of kMini45 (rounded to counts).
  const RawGages fx290 = {6862, 265, -3689, -20000, -3349, 19943};
  Calibration cal;
  CHECK(prepare_calibration(mini45(), cal) == CalibrationError::None);
  const bf::Wrench6 w = gages_to_wrench(cal, fx290, GageBias{});
  DOUBLES_EQUAL(290.0, w[0].to_double(), 0.2);  // gage rounding to whole counts: ~0.1 N
  DOUBLES_EQUAL(0.0, w[1].to_double(), 0.2);
  DOUBLES_EQUAL(0.0, w[2].to_double(), 0.2);
  DOUBLES_EQUAL(0.0, w[3].to_double(), 0.01);
}

TEST(AtiCalibration, UnitCodesConvertToSi) {
  RawCalibration raw = mini45();
  raw.units = UnitCodes{1, 1};  // lbf, lbf-in
  Calibration cal;
  CHECK(prepare_calibration(raw, cal) == CalibrationError::None);
  const RawGages g = {1000, -2000, 3000, -4000, 5000, -6000};
  const bf::Wrench6 w = gages_to_wrench(cal, g, GageBias{});
  for (int i = 0; i < 6; ++i) {
    const double unit = i < 3 ? 4.4482216152605 : 0.112984829027617;
    DOUBLES_EQUAL(reference(raw, g, GageBias{}, i, unit), w[static_cast<std::size_t>(i)].to_double(), 2.0 / 65536.0);
  }
}

TEST(AtiCalibration, CountsPerUnitDivide) {
  RawCalibration raw = mini45();
  raw.counts = CountsPerUnit{500000, 2000000};
  Calibration cal;
  CHECK(prepare_calibration(raw, cal) == CalibrationError::None);
  const RawGages g = {100, 200, -300, 400, -500, 600};
  const bf::Wrench6 w = gages_to_wrench(cal, g, GageBias{});
  for (int i = 0; i < 6; ++i)
    DOUBLES_EQUAL(reference(raw, g, GageBias{}, i), w[static_cast<std::size_t>(i)].to_double(), 1.5 / 65536.0);
}

TEST(AtiCalibration, RejectsBrokenTables) {
  Calibration cal;
  RawCalibration raw = mini45();
  raw.matrix_bits[2][3] = 0x7FC00000u;  // NaN
  CHECK(prepare_calibration(raw, cal) == CalibrationError::NotFinite);
  CHECK_FALSE(cal.valid);
  raw = mini45();
  raw.matrix_bits[5][0] = 0xFF800000u;  // -inf
  CHECK(prepare_calibration(raw, cal) == CalibrationError::NotFinite);
  raw = mini45();
  raw.counts.torque = 0;
  CHECK(prepare_calibration(raw, cal) == CalibrationError::ZeroCounts);
  raw = mini45();
  raw.units.force = 9;
  CHECK(prepare_calibration(raw, cal) == CalibrationError::UnknownUnit);
  raw = mini45();
  raw.matrix_bits[0][0] = std::bit_cast<std::uint32_t>(3.0e30f);  // 3e24 N per count: absurd
  CHECK(prepare_calibration(raw, cal) == CalibrationError::OutOfRange);
}

TEST(AtiCalibration, ZeroRowAndSubnormalsAreFine) {
  RawCalibration raw = mini45();
  for (auto& b : raw.matrix_bits[4]) b = 0;
  raw.matrix_bits[5][1] = 0x00000001u;  // 2^-149
  Calibration cal;
  CHECK(prepare_calibration(raw, cal) == CalibrationError::None);
  const bf::Wrench6 w = gages_to_wrench(cal, RawGages{32767, 32767, 32767, 32767, 32767, 32767}, GageBias{});
  LONGS_EQUAL(0, w[4].raw());
}

TEST(AtiCalibration, OutputSaturatesInsteadOfWrapping) {
  // 1 N per gage count on Fx (k = 2^20 at shift 20): full-scale gages give ~196,602 N, beyond
  // Q15.16. prepare_calibration refuses such a matrix (below); the conversion still saturates.
  Calibration cal;
  CHECK(prepare_calibration(mini45(), cal) == CalibrationError::None);
  for (auto& k : cal.k[0]) k = 1 << 20;
  cal.shift[0] = 20;
  bf::Wrench6 w = gages_to_wrench(cal, RawGages{32767, 32767, 32767, 32767, 32767, 32767}, GageBias{});
  CHECK(w[0] == bf::q16::max());
  w = gages_to_wrench(cal, RawGages{-32768, -32768, -32768, -32768, -32768, -32768}, GageBias{});
  CHECK(w[0] == bf::q16::min());
}

// Found by fuzz_ati_driver (tests/fuzz): a matrix whose full-scale output is beyond Q15.16 was
// accepted, and a sample saturated at +-32768 N was then delivered as trusted.
TEST(AtiCalibration, MatrixThatCouldSaturateTheOutputIsRefused) {
  RawCalibration raw = mini45();
  for (auto& b : raw.matrix_bits[0]) b = std::bit_cast<std::uint32_t>(1.0e6f);  // 1 N per count
  Calibration cal;
  CHECK(prepare_calibration(raw, cal) == CalibrationError::OutOfRange);
  CHECK_FALSE(cal.valid);
  raw = mini45();
  raw.matrix_bits[1][0] = 0x4EA70B00u;  // the fuzzer's: 1.4e9 counts per gage count, on Fy
  CHECK(prepare_calibration(raw, cal) == CalibrationError::OutOfRange);
  // Just inside: sum |K| * 65535 below 32768 N on the row (0.08 N per count on each of six gages).
  raw = mini45();
  for (auto& b : raw.matrix_bits[2]) b = std::bit_cast<std::uint32_t>(0.08e6f);
  CHECK(prepare_calibration(raw, cal) == CalibrationError::None);
  const bf::Wrench6 w = gages_to_wrench(cal, RawGages{32767, 32767, 32767, 32767, 32767, 32767}, GageBias{});
  CHECK(w[2] < bf::q16::max());
  GageBias low;  // the worst bias inside the gage range
  low.q8.fill(-32768 * 256);
  CHECK(gages_to_wrench(cal, RawGages{32767, 32767, 32767, 32767, 32767, 32767}, low)[2] < bf::q16::max());
  // and a real Mini45 matrix passes (mini45(): the emulator's calibration)
  CHECK(prepare_calibration(mini45(), cal) == CalibrationError::None);
}

TEST(AtiCalibration, AbsurdBiasIsBoundedNotUndefined) {
  Calibration cal;
  CHECK(prepare_calibration(mini45(), cal) == CalibrationError::None);
  GageBias b;
  b.q8 = {INT32_MAX, INT32_MIN, INT32_MAX, INT32_MIN, INT32_MAX, INT32_MIN};
  const bf::Wrench6 w = gages_to_wrench(cal, RawGages{-32768, 32767, -32768, 32767, -32768, 32767}, b);
  // d clamped at -+2^25 counts/256: a finite, deterministic (if meaningless) wrench.
  GageBias c;
  c.q8 = {1 << 25, -(1 << 25), 1 << 25, -(1 << 25), 1 << 25, -(1 << 25)};
  CHECK(w == gages_to_wrench(cal, RawGages{0, 0, 0, 0, 0, 0}, c));
}
