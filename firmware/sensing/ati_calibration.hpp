// From the board's calibration (float32 matrix, counts per unit, unit codes) to the integer form
// the hot path uses, and the per-sample conversion raw gages -> wrench.
//
//   F_i = sum_j M[i][j] * (sg_j - bias_j) / CpF   (rows 0-2; rows 3-5 use CpT)   [manual section 10]
//
// Q formats (why): the factor K_ij = M_ij * unit_to_SI / CpF (N or N*m per gage count) spans
// several decades across a row (a Mini45's cross-axis terms are ~1e-3 of its main terms), so each
// row keeps its own binary exponent (block floating point): K_ij ~= k_ij / 2^shift_i with
// |k_ij| < 2^30 for the row's largest entry, i.e. >= 30 significant bits where float32 gives 24.
// Differences d_j = sg_j*2^8 - bias_q8_j are Q23.8 (|d| < 2^25); the 64-bit dot product
// sum k_ij d_j (< 6 * 2^55) is rounded once to Q15.16 (N, N*m): resolution 15 uN / 15 uN*m,
// range +-32768, far beyond a Mini45's +-290 N / +-10 N*m, so saturation there means a broken
// calibration, not a real load. No float anywhere: the start-up conversion decodes the IEEE 754
// bits exactly (ati_float32.hpp) and divides by CpF in integers.
#pragma once

#include <array>
#include <cstdint>

#include "firmware/common/types.hpp"
#include "firmware/sensing/ati_protocol.hpp"
#include "firmware/sensing/bias.hpp"

namespace bf::sensing::ati {

struct RawCalibration {
  std::array<std::array<std::uint32_t, 6>, 6> matrix_bits{};  // [axis Fx..Tz][gage 0..5], IEEE 754 bits
  CountsPerUnit counts{};
  UnitCodes units{};
};

struct Calibration {
  std::array<std::array<std::int32_t, 6>, 6> k{};  // k_ij = K_ij * 2^shift_i
  std::array<std::uint8_t, 6> shift{};             // per-row exponent, 9..60
  bool valid = false;
};

enum class CalibrationError : std::uint8_t { None, NotFinite, ZeroCounts, UnknownUnit, OutOfRange };

CalibrationError prepare_calibration(const RawCalibration& raw, Calibration& out);

// Raw gages minus bias, times the matrix: the wrench in the sensor frame (N, N*m), saturating.
Wrench6 gages_to_wrench(const Calibration& cal, const RawGages& g, const GageBias& bias);

namespace detail {
// round(x * 2^sh / d) for x < 2^58, 0 < d < 2^63; false when the result would be >= limit.
bool scaled_ratio(std::uint64_t x, int sh, std::uint64_t d, std::uint64_t limit, std::uint64_t& out);
}  // namespace detail

}  // namespace bf::sensing::ati
