// Per-cycle and total limits on the RELATIVE RKorr sent to the robot (pure function).
//
// RELATIVE mode: each RKorr is a per-cycle increment the robot adds up (its POSCORR object). The
// robot stops RSI past its POSCORR envelope (default +-5 mm, +-5 deg); the firmware keeps inside
// it so that the cell, not the robot, decides what happens at the edge (Fault::CorrectionLimit,
// which retracts). Per axis, in this order:
//   1. the increment is clamped to +-max_step (StepClipped);
//   2. the running total plus the increment is clamped to +-max_total (TotalClipped): the applied
//      increment is what brings the total exactly to the limit, never past it.
// The state is the total the robot has been sent; reset it when RSI (re)starts.
#pragma once

#include <cstdint>

#include "firmware/common/types.hpp"

namespace bf::rsi {

struct LimiterConfig {
  // Defaults equal app's CellConfig (max_step_mm, ...) and the robot's POSCORR defaults.
  fx::q16 max_step_mm = fx::q16::lit(0.5);
  fx::q16 max_step_deg = fx::q16::lit(0.1);
  fx::q16 max_total_mm = fx::q16::lit(5.0);
  fx::q16 max_total_deg = fx::q16::lit(5.0);
};

struct LimiterState {
  Pose6 total{};  // sum of every applied increment since reset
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

// Limits must be > 0 and max_step <= max_total; otherwise the configuration is refused
// (Fault::InvalidParameter at the parameter service).
bool valid(const LimiterConfig& cfg);

LimitResult limit_correction(const LimiterConfig& cfg, LimiterState& state, const Pose6& requested);

}  // namespace bf::rsi
