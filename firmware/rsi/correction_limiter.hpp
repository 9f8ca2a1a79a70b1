// Per-cycle and total limits on the RELATIVE RKorr sent to the robot (pure function).
//
// RELATIVE mode: each RKorr is a per-cycle increment the robot adds up (its POSCORR object). The
// robot stops RSI past its POSCORR envelope (default +-5 mm, +-5 deg); the firmware keeps inside
// it so that the cell, not the robot, decides what happens at the edge (Fault::CorrectionLimit,
// which retracts). Per axis, in this order:
//   1. the increment is rounded to the wire's resolution (1e-4, what the robot will read);
//   2. it is clamped to +-max_step (StepClipped);
//   3. the running total plus the increment is clamped to +-max_total (TotalClipped): the applied
//      increment brings the total exactly to the limit, never past it.
// The total is kept in wire units (1e-4 mm / deg, int32), so it equals the sum of the decimals
// the robot received exactly: a q16 total would drift from the robot's by up to half a wire step
// per cycle (0.025 mm after 500 cycles of "0.0100"), and the robot would cross POSCORR first.
// `applied` formats (rsi_number.hpp) to exactly the units that were counted.
// The state is what the robot has been sent; reset it when RSI (re)starts.
#pragma once

#include <array>
#include <cstdint>

#include "firmware/common/types.hpp"
#include "firmware/rsi/rsi_number.hpp"

namespace bf::rsi {

struct LimiterConfig {
  // Defaults equal app's CellConfig (max_step_mm, ...) and the robot's POSCORR defaults.
  fx::q16 max_step_mm = fx::q16::lit(0.5);
  fx::q16 max_step_deg = fx::q16::lit(0.1);
  fx::q16 max_total_mm = fx::q16::lit(5.0);
  fx::q16 max_total_deg = fx::q16::lit(5.0);
};

struct LimiterState {
  std::array<std::int32_t, 6> total_units{};  // X Y Z A B C, in 1e-4 mm / 1e-4 deg: the truth
  Pose6 total{};                              // the same as q16, written by limit_correction (read only)
};

enum LimitFlag : std::uint8_t {
  kStepClipped = 1U << 0,   // some axis asked for more than max_step this cycle
  kTotalClipped = 1U << 1,  // some axis would have left the +-max_total envelope
};

struct LimitResult {
  Pose6 applied{};
  std::uint8_t flags = 0;  // LimitFlag bits
  std::uint8_t axes = 0;   // bit i set: axis i (X, Y, Z, A, B, C) was clipped (either rule)
};

// Limits must be > 0 and max_step <= max_total, max_total <= 1000 mm / 180 deg; otherwise the
// configuration is refused (Fault::InvalidParameter at the parameter service).
bool valid(const LimiterConfig& cfg);

LimitResult limit_correction(const LimiterConfig& cfg, LimiterState& state, const Pose6& requested);

// The limits in wire units (1e-4 mm / 1e-4 deg), as limit_correction works with them. Derived once
// per configuration (app::CellModel holds them), the per-cycle call converts nothing; the result
// is the same as limit_correction(cfg, ...) with the config they came from.
struct LimiterUnits {
  std::int32_t step_mm = 0, step_deg = 0, total_mm = 0, total_deg = 0;
};
constexpr LimiterUnits to_units(const LimiterConfig& cfg) {
  return {to_wire_units(fx::abs(cfg.max_step_mm)), to_wire_units(fx::abs(cfg.max_step_deg)),
          to_wire_units(fx::abs(cfg.max_total_mm)), to_wire_units(fx::abs(cfg.max_total_deg))};
}
LimitResult limit_correction(const LimiterUnits& lim, LimiterState& state, const Pose6& requested);

}  // namespace bf::rsi
