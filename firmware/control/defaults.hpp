// Default controller configuration: the paper's domains, output singletons and base gains
// (§4.1), and the reconstructed rule bases (Tables 1 and 2; reasoning in docs/fuzzy-rule-bases.md).
// This is the one place these defaults are written: the CAN parameter table reads its defaults
// from these objects.
#pragma once

#include "firmware/control/fuzzy_pid.hpp"
#include "firmware/control/speed_gain.hpp"

namespace bf::control {

using namespace fx::literals;

namespace tables {
// Rows: e term NB..PB; columns: ec term NB..PB. e = F_ref - F, ec = e[k] - e[k-1].
// Every table is even: T[i][j] == T[6-i][6-j] (the paper's principles depend on |e|, |ec| and on
// whether the error is growing or shrinking, never on which side of the reference it is).

// Table 1 (FC1) dKp: large |e| -> large Kp (slightly less when the error already shrinks fast);
// medium |e| -> smaller Kp to prevent overshoot, smallest when |ec| is large; small |e| -> small Kp.
inline constexpr RuleTable kDkp{{
    {PB, PB, PB, PB, PB, PM, PM},  // e NB
    {PB, PB, PM, PM, PM, PS, PS},  // e NM
    {PB, PM, PM, PM, PM, PS, PS},  // e NS
    {PS, PS, PM, PS, PM, PS, PS},  // e ZO
    {PS, PS, PM, PM, PM, PM, PB},  // e PS
    {PS, PS, PM, PM, PM, PB, PB},  // e PM
    {PM, PM, PB, PB, PB, PB, PB},  // e PB
}};
// Table 1 dKi: large |e| -> Ki = 0 (NB cancels Ki0: no integral saturation); medium |e| -> smaller
// Ki, smaller still when |ec| is large; small |e| -> Ki near Ki0 to remove the steady-state error.
inline constexpr RuleTable kDki{{
    {NB, NB, NB, NB, NB, NB, NB},
    {NB, NB, NM, NS, NS, NM, NM},
    {NM, NM, NS, ZO, ZO, NS, NS},
    {NS, ZO, ZO, ZO, ZO, ZO, NS},
    {NS, NS, ZO, ZO, NS, NM, NM},
    {NM, NM, NS, NS, NM, NB, NB},
    {NB, NB, NB, NB, NB, NB, NB},
}};
// Table 1 dKd: large |e| -> larger Kd to prevent overshoot; medium |e| -> medium Kd; small |e| ->
// medium Kd when |ec| is small, smaller Kd when |ec| is large.
inline constexpr RuleTable kDkd{{
    {PM, PB, PB, PB, PB, PB, PM},  // e NB
    {PM, PM, PB, PB, PB, PM, PM},  // e NM
    {PS, PM, PB, PB, PB, PM, PS},  // e NS
    {PS, PM, PM, PM, PM, PM, PS},  // e ZO
    {PS, PM, PB, PB, PB, PM, PS},  // e PS
    {PM, PM, PB, PB, PB, PM, PM},  // e PM
    {PM, PB, PB, PB, PB, PB, PM},  // e PB
}};
// Table 2 (FC2) lambda_p: output terms NB..PB are 2.2..1.0 (the paper's order). Far beyond FC1's
// domain and not yet converging -> the largest boost; converging fast -> a smaller one (brake).
inline constexpr RuleTable kLambdaP{{
    {NB, NB, NB, NM, NS, ZO, PS},
    {NB, NB, NM, NS, ZO, PS, PM},
    {NM, NM, NS, ZO, PS, PM, PB},
    {PB, PB, PB, PB, PB, PB, PB},
    {PB, PM, PS, ZO, NS, NM, NM},
    {PM, PS, ZO, NS, NM, NB, NB},
    {PS, ZO, NS, NM, NB, NB, NB},
}};
// Table 2 lambda_d: output terms NB..PB are 2.0..1.0. Converging fast from far away -> the largest
// Kd boost (damps the approach so the boosted Kp does not overshoot); diverging -> little.
inline constexpr RuleTable kLambdaD{{
    {PM, PS, ZO, NS, NM, NB, NB},
    {PB, PM, PS, ZO, NS, NM, NB},
    {PB, PB, PM, PS, ZO, NS, NM},
    {PB, PB, PB, PB, PB, PB, PB},
    {NM, NS, ZO, PS, PM, PB, PB},
    {NB, NM, NS, ZO, PS, PM, PB},
    {NB, NB, NM, NS, ZO, PS, PM},
}};
}  // namespace tables

constexpr FuzzyAxis make_axis(const std::array<q16, kTerms>& p) {
  FuzzyAxis a{};
  (void)a.set_points(p);
  return a;
}

constexpr FuzzyPidConfig default_fuzzy_pid_config() {
  FuzzyPidConfig c{};
  // The paper's tables (Tables 1 and 2, docs/fuzzy-rule-bases.md) and structure. The base gains,
  // FC1's domains and output ranges, FC2's switch and the integral limit were tuned for the product
  // (issue 13, docs/controller.md "Tuning"): a coordinate search on the training seeds 1..10 of
  // the bench's 13 distinct families (realistic.scn, the cell configured for 15 N/mm), scored on
  // the ratio to the PID the bench tunes once; the bench's test seeds (101..120) judge it.
  // What it found: a PID core near the tuned PID's (Ki high: the robot's correction is the
  // integral of u, so I acts on the surface's slope), FC1 narrowed to the quality band (e +-2.3 N,
  // ec +-2.8 N/cycle) where it shapes the gains, and FC2 on beyond the +-1.5 N band, where its
  // lambda_p lifts the speed gain loop's correction limit (fc2_scales_limit).
  c.base = {0.125_q16, 9.6_q16, 0.32_q16};
  c.mode = TuningMode::Dual;
  c.tc_us = 4000;
  c.fc1_e = make_axis({-2.34375_q16, -1.5625_q16, -0.78125_q16, 0_q16, 0.78125_q16, 1.5625_q16, 2.34375_q16});
  c.fc1_ec = make_axis({-2.8125_q16, -1.875_q16, -0.9375_q16, 0_q16, 0.9375_q16, 1.875_q16, 2.8125_q16});
  c.dkp = {{-0.08_q16, -0.053333_q16, -0.026667_q16, 0_q16, 0.026667_q16, 0.053333_q16, 0.08_q16}, tables::kDkp};
  c.dki = {{-0.25_q16, -0.166667_q16, -0.083333_q16, 0_q16, 0.083333_q16, 0.166667_q16, 0.25_q16}, tables::kDki};
  c.dkd = {{-0.05_q16, -0.033333_q16, -0.016667_q16, 0_q16, 0.016667_q16, 0.033333_q16, 0.05_q16}, tables::kDkd};
  c.fc2_e = make_axis({-18_q16, -12_q16, -6_q16, 0_q16, 6_q16, 12_q16, 18_q16});
  c.fc2_ec = make_axis({-21_q16, -15_q16, -9_q16, 0_q16, 9_q16, 15_q16, 21_q16});
  // FC2 (docs/controller.md "FC2"): Table 2's rules; lambda_p's singletons spread 1.25x wider than
  // the paper's (up to 2.5 for its 2.2: the tuning), lambda_d the paper's. Where FC2 is on,
  // lambda_p also scales the cycle's correction limit (fc2_scales_limit): its boost reaches the robot.
  c.lambda_p = {{2.5_q16, 2.25_q16, 2.0_q16, 1.75_q16, 1.5_q16, 1.25_q16, 1.0_q16}, tables::kLambdaP};
  c.lambda_d = {{2.0_q16, 1.8_q16, 1.6_q16, 1.5_q16, 1.4_q16, 1.2_q16, 1.0_q16}, tables::kLambdaD};
  // delta: the issue's +-1.5 N quality band; off below 0.5 N (hysteresis).
  c.delta_on = 1.5_q16;
  c.delta_off = 0.5_q16;
  // The gains FC1 reaches are the ceilings (FC2's lambdas scale dKp and dKd within them); the
  // delay-aware margin (loop_margin.hpp) checks these at the configured stiffness.
  c.gain_min = {0_q16, 0_q16, 0_q16};
  c.gain_max = {c.base.kp + c.dkp.singletons[PB], c.base.ki + c.dki.singletons[PB], c.base.kd + c.dkd.singletons[PB]};
  c.i_limit = 0.064_q16;
  c.output_unit_mm = 0.1_q16;  // the PID sum is read in 0.1 mm (docs/controller.md, "Units")
  return c;
}

// A traditional fixed-gain PID with the given gains and otherwise the defaults.
constexpr FuzzyPidConfig fixed_gain_config(q16 kp, q16 ki, q16 kd) {
  FuzzyPidConfig c = default_fuzzy_pid_config();
  c.mode = TuningMode::FixedGain;
  c.base = {kp, ki, kd};
  c.gain_min = {fx::min_of(kp, q16::zero()), q16::zero(), fx::min_of(kd, q16::zero())};
  c.gain_max = {fx::max_of(kp, q16::zero()), fx::max_of(ki, q16::zero()), fx::max_of(kd, q16::zero())};
  return c;
}

}  // namespace bf::control

namespace bf::control {
// Speed gain loop defaults: 10 mm/s nominal correction speed (0.04 mm per 4 ms cycle, 0.6 N per
// cycle on a 15 N/mm wheel), up to 3x for large deviations (docs/controller.md).
constexpr SpeedGainConfig default_speed_gain_config() {
  SpeedGainConfig c{};
  c.enabled = true;
  c.v_base_mm_s = 10_q16;
  c.tc_us = 4000;
  c.abs_e = make_axis({0_q16, 1_q16, 2_q16, 4_q16, 6_q16, 9_q16, 12_q16});
  c.lambda_v = {1_q16, 1_q16, 1.2_q16, 1.5_q16, 2_q16, 2.5_q16, 3_q16};
  return c;
}
}  // namespace bf::control
