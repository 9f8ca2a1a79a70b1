// The speed gain loop (§3.2, eq. 12): when the force deviation is large the robot may move
// faster along the belt normal. Here that is a limit on the per-cycle correction:
//   u_limit = v_base * tc * lambda_v(|e|)        (mm per cycle)
// with v_base the nominal correction speed (mm/s) and lambda_v a one-input fuzzy map of |e|
// (7 triangular terms over |e|, singleton outputs, the same inference as FC1/FC2).
// The controller's output is clamped to +-u_limit (fuzzy_pid.hpp), so in steady grinding the
// correction rate stays gentle, and a sudden disturbance (blade edge, profile error) is met with up
// to lambda_v_max times the speed. docs/controller.md gives the defaults' reasoning.
#pragma once

#include <array>
#include <cstdint>

#include "firmware/control/fuzzy.hpp"

namespace bf::control {

struct SpeedGainConfig {
  bool enabled = true;
  q16 v_base_mm_s{};             // nominal correction speed, mm/s
  std::uint32_t tc_us = 4000;    // control period
  FuzzyAxis abs_e{};             // 7 base points over |e| (N), first one 0
  std::array<q16, kTerms> lambda_v{};  // singleton outputs (>= 1)
};

// Per-cycle correction limit (mm per cycle) for this |e|. With the loop disabled, lambda_v = 1.
q16 correction_limit(const SpeedGainConfig& c, q16 abs_e, q16* lambda_out = nullptr);

// Structural validation (axis increasing from 0, lambdas in [1, 10], speed positive).
bool valid(const SpeedGainConfig& c);

}  // namespace bf::control
