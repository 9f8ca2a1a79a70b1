// ATI NETCANOEM CAN protocol (manual 9610-05-1030 rev. 04, section 7 and Tables 4.2/4.3): IDs,
// opcodes, request frames and the byte layout of every response. Pure functions, no state; the
// driver (ati_driver.hpp) and the emulator (host-tools/lib/emulators) both build on this file,
// while the tests check it against frames written byte by byte from the manual's tables.
//
// Framing: classic CAN, 11-bit IDs, ID = (base << 4) | opcode, base 7 bits (factory 0x20).
// All data big-endian. A request's DLC equals its payload length; no RTR frames.
#pragma once

#include <array>
#include <cstdint>

#include "firmware/sensing/ati_float32.hpp"
#include "hal/can.hpp"

namespace bf::sensing::ati {

inline constexpr std::uint8_t kDefaultBaseId = 0x20;
inline constexpr std::uint8_t kMaxBaseId = 0x7F;
inline constexpr std::uint8_t kDefaultBaudCode = 7;  // 2 Mbit/s / (7 + 1) = 250 kbit/s (factory)
inline constexpr std::uint8_t kCalibrationSlots = 16;
inline constexpr std::uint32_t kDefaultCountsPerUnit = 1'000'000;  // every Mini45 calibration; fw < 3.7

enum class Op : std::uint8_t {
  ReadSg = 0x0,           // request DLC 0 -> SG frame 1 (same ID, DLC 8) + SG frame 2 (op 0x1, DLC 6)
  SgFrame2 = 0x1,         // response only
  MatrixRow = 0x2,        // request DLC 1 (row) -> op 0x2, 0x3, 0x4 frames (SG0/1, SG2/3, SG4/5)
  MatrixSg23 = 0x3,       // response only
  MatrixSg45 = 0x4,       // response only
  SerialNumber = 0x5,     // DLC 0 -> DLC 8 ASCII
  SetCalibration = 0x6,   // DLC 1 slot -> DLC 1 echo
  CountsPerUnit = 0x7,    // DLC 0 -> DLC 8: u32 counts/force, u32 counts/torque
  UnitCodes = 0x8,        // DLC 0 -> DLC 2 (fw >= 3.7)
  DiagnosticAdc = 0x9,    // DLC 1 index -> DLC 2 u16 (fw >= 3.8)
  Reset = 0xC,            // DLC 0 -> nothing
  SetBaseId = 0xD,        // DLC 1 -> DLC 0, applied at next power-up
  SetBaud = 0xE,          // DLC 1 -> DLC 0, applied at next power-up
  FirmwareVersion = 0xF,  // DLC 0 -> DLC 4: major, minor, build u16
};

constexpr std::uint32_t can_id(std::uint8_t base, Op op) {
  return (std::uint32_t{static_cast<std::uint8_t>(base & kMaxBaseId)} << 4) | static_cast<std::uint32_t>(op);
}
constexpr std::uint8_t opcode_of(std::uint32_t id) { return static_cast<std::uint8_t>(id & 0xFu); }
constexpr std::uint8_t base_of(std::uint32_t id) { return static_cast<std::uint8_t>((id >> 4) & kMaxBaseId); }
// Acceptance filter for the 16 IDs of one board.
constexpr hal::CanFilter base_filter(std::uint8_t base) { return hal::CanFilter{can_id(base, Op::ReadSg), 0x7F0u}; }

// Bit rate for a baud code: 2 Mbit/s / (code + 1).
constexpr std::uint32_t bit_rate_of(std::uint8_t code) { return 2'000'000u / (std::uint32_t{code} + 1u); }

// --- requests -------------------------------------------------------------------------------
constexpr hal::CanFrame request(std::uint8_t base, Op op) {
  hal::CanFrame f;
  f.id = can_id(base, op);
  f.dlc = 0;
  return f;
}
constexpr hal::CanFrame request(std::uint8_t base, Op op, std::uint8_t arg) {
  hal::CanFrame f = request(base, op);
  f.dlc = 1;
  f.data[0] = arg;
  return f;
}

// --- status word (Table 4.3) ----------------------------------------------------------------
namespace status {
inline constexpr std::uint16_t kWatchdogReset = 1u << 0;
inline constexpr std::uint16_t kAdcHigh = 1u << 1;
inline constexpr std::uint16_t kAdcLow = 1u << 2;
inline constexpr std::uint16_t kGroundOutOfRange = 1u << 3;
inline constexpr std::uint16_t kSupplyHigh = 1u << 4;
inline constexpr std::uint16_t kSupplyLow = 1u << 5;
inline constexpr std::uint16_t kBadCalibration = 1u << 6;
inline constexpr std::uint16_t kEepromFailure = 1u << 7;
inline constexpr std::uint16_t kConfigInvalid = 1u << 8;
inline constexpr std::uint16_t kTemperatureHigh = 1u << 11;
inline constexpr std::uint16_t kTemperatureLow = 1u << 12;
inline constexpr std::uint16_t kCanBusError = 1u << 14;
inline constexpr std::uint16_t kAnyError = 1u << 15;
// Bits after which the sample is not trustworthy (marked * in the manual): 1-7, 11, 12.
inline constexpr std::uint16_t kCritical = 0x18FEu;
}  // namespace status

// --- responses ------------------------------------------------------------------------------
inline constexpr std::int16_t kGageMax = 32767;
inline constexpr std::int16_t kGageMin = -32768;

enum class Check : std::uint8_t { Ok, WrongId, WrongDlc, WrongFormat };

// A received frame is one of ours when it is a standard data frame on the board's 16 IDs.
constexpr Check check_frame(const hal::CanFrame& f, std::uint32_t want_id, std::uint8_t want_dlc) {
  if (f.extended || f.rtr) return Check::WrongFormat;
  if (f.id != want_id) return Check::WrongId;
  if (f.dlc != want_dlc) return Check::WrongDlc;
  return Check::Ok;
}

// SG frame 1: status u16, sg0, sg2, sg4 (i16 each). Frame 2: sg1, sg3, sg5. Gages interleave.
struct SgFrame1 {
  std::uint16_t status = 0;
  std::int16_t sg0 = 0, sg2 = 0, sg4 = 0;
};
struct SgFrame2 {
  std::int16_t sg1 = 0, sg3 = 0, sg5 = 0;
};
using Gages = std::array<std::int16_t, 6>;

constexpr SgFrame1 parse_sg1(const hal::CanFrame& f) {
  return SgFrame1{load_be16(&f.data[0]), load_be_i16(&f.data[2]), load_be_i16(&f.data[4]), load_be_i16(&f.data[6])};
}
constexpr SgFrame2 parse_sg2(const hal::CanFrame& f) {
  return SgFrame2{load_be_i16(&f.data[0]), load_be_i16(&f.data[2]), load_be_i16(&f.data[4])};
}
// Undo the interleave: gage j at index j.
constexpr Gages reorder(const SgFrame1& a, const SgFrame2& b) { return Gages{a.sg0, b.sg1, a.sg2, b.sg3, a.sg4, b.sg5}; }

// Matrix row response frame k (0..2, ops 0x2..0x4): two float32 BE, for gages 2k and 2k+1.
constexpr Op matrix_frame_op(int k) { return static_cast<Op>(0x2 + k); }
struct FloatPair {
  std::uint32_t first = 0, second = 0;  // raw IEEE 754 bits
};
constexpr FloatPair parse_matrix_frame(const hal::CanFrame& f) { return FloatPair{load_be32(&f.data[0]), load_be32(&f.data[4])}; }

struct CountsPerUnit {
  std::uint32_t force = kDefaultCountsPerUnit, torque = kDefaultCountsPerUnit;
};
constexpr CountsPerUnit parse_counts(const hal::CanFrame& f) { return CountsPerUnit{load_be32(&f.data[0]), load_be32(&f.data[4])}; }

struct FirmwareVersion {
  std::uint8_t major = 0, minor = 0;
  std::uint16_t build = 0;
  constexpr bool at_least(std::uint8_t maj, std::uint8_t min) const { return major > maj || (major == maj && minor >= min); }
};
constexpr FirmwareVersion parse_version(const hal::CanFrame& f) { return FirmwareVersion{f.data[0], f.data[1], load_be16(&f.data[2])}; }

// Unit codes: force 1 lbf, 2 N, 3 klbf, 4 kN, 5 kgf, 6 gf; torque 1 lbf-in, 2 lbf-ft, 3 N-m,
// 4 N-mm, 5 kgf-cm, 6 kN-m.
inline constexpr std::uint8_t kForceNewton = 2;
inline constexpr std::uint8_t kTorqueNewtonMetre = 3;
struct UnitCodes {
  std::uint8_t force = kForceNewton, torque = kTorqueNewtonMetre;
};
constexpr UnitCodes parse_units(const hal::CanFrame& f) { return UnitCodes{f.data[0], f.data[1]}; }

// Exact-enough rational factor to SI (N or N*m) for a unit code: num/den, num < 2^33, den < 2^30.
// den == 0 marks an unknown code.
struct UnitFactor {
  std::uint64_t num = 1, den = 1;
};
UnitFactor force_unit_to_newton(std::uint8_t code);
UnitFactor torque_unit_to_newton_metre(std::uint8_t code);

}  // namespace bf::sensing::ati
