// Stability bound of the force loop (§4.2, eqs. 16-21).
//
// The paper reduces the loop (controller K_fc, robot G_rs, contact stiffness L_p, sensing G_d) with
// the Routh criterion to eq. 20 and, for T_r -> 0, to eq. 21:  K_fc < 2 / L_p.
// In our units (the PID sum in output units of output_unit_mm per cycle, e in N) this is exactly
// the bound of the discrete integrator loop F[k+1] = F[k] + L K_p (F_ref - F[k]): |1 - K_p L| < 1,
// with L = L_p * output_unit_mm the stiffness in N per output unit.
//
// A configuration is judged by its largest effective proportional gain: FC1 alone can reach
// Kp0 + max(dKp); with FC2, Kp0 + max(lambda_p) * max(dKp); both capped by gain_max.kp. It is
// stable with margin m when  K_eff * L_p < 2 (1 - m) (strict: equality is an undamped oscillation).
#pragma once

#include "firmware/control/fuzzy_pid.hpp"

namespace bf::control {

struct StabilityVerdict {
  bool stable = false;   // K_eff * L_p < 2 (1 - margin), decided exactly
  q16 kp_eff_max{};      // largest effective Kp the configuration can produce
  q16 bound{};           // 2 / L (L = L_p * output_unit_mm: N per output unit)
  q16 ratio{};           // kp_eff_max / bound (< 1 is stable; 1 - ratio is the margin achieved)
};

// stiffness: L_p in N/mm (> 0), converted with c.output_unit_mm; margin: required fraction in [0, 1).
StabilityVerdict check_stability(const FuzzyPidConfig& c, q16 stiffness_n_per_mm, q16 margin);

// Largest effective proportional gain of a configuration (see above).
q16 max_effective_kp(const FuzzyPidConfig& c);

}  // namespace bf::control
