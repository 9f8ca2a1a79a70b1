// Fuzzy inference, as the paper's FC1/FC2 use it (docs/fuzzy-rule-bases.md):
//   * 7 triangular terms {NB, NM, NS, ZO, PS, PM, PB} per input, peaks at the 7 base points of the
//     input's domain, each triangle reaching zero at its neighbours' peaks (a Ruspini partition:
//     memberships of any input sum to exactly 1); the input is clamped to its domain first, so the
//     outer terms act as shoulders;
//   * 7x7 rule base: each (e-term, ec-term) cell names one output term;
//   * zero-order Takagi-Sugeno: each output term is a singleton (the paper's seven values),
//     rule strength = product of the two memberships (AND = product), output = weighted average.
// Because at most two neighbouring terms of each input are active and their memberships sum to 1,
// only 4 rules fire and the weight sum is exactly 1: the weighted average needs no division, and
// the result is a bilinear interpolation of the rule table's singletons (FiringRules below). The FLL export
// (host-tools) describes exactly this system to fuzzylite, which the tests use as an oracle.
//
// Q formats: inputs, base points, singletons and outputs Q15.16 (q16); memberships Q1.30.
#pragma once

#include <array>
#include <cstdint>

#include "firmware/fixed/fixed.hpp"

namespace bf::control {

using fx::q16;
using fx::q30;

inline constexpr std::size_t kTerms = 7;
enum Term : std::int8_t { NB = 0, NM = 1, NS = 2, ZO = 3, PS = 4, PM = 5, PB = 6 };

// One input's domain: 7 strictly increasing base points (term peaks) and the reciprocal of each
// gap (precomputed by set_points so inference needs no division).
struct FuzzyAxis {
  std::array<q16, kTerms> points{};
  std::array<q30, kTerms - 1> inv_gap{};  // 1/(p[i+1]-p[i]) scaled: see fuzzify(); Q1.30 of gap^-1 / 2^kInvShift
  static constexpr int kInvShift = 4;     // gaps down to 1/16 N are representable

  // Sets the base points; returns false (and changes nothing) unless strictly increasing with
  // every gap >= 2^-kInvShift... and the whole span inside q16.
  constexpr bool set_points(const std::array<q16, kTerms>& p);
};

// Active pair of an input: terms lo and lo+1 with memberships (1 - w) and w, w in Q1.30 [0, 1].
struct Membership {
  std::uint8_t lo = 0;
  q30 w{};
};

using RuleTable = std::array<std::array<std::int8_t, kTerms>, kTerms>;  // [e term][ec term] -> output term

struct FuzzyOutput {
  std::array<q16, kTerms> singletons{};  // output value of NB..PB
  RuleTable rules{};
};

// Degree to which x belongs to each active term. Clamps x to [points[0], points[6]].
Membership fuzzify(const FuzzyAxis& axis, q16 x);

// The 4 rules that fire for a pair of memberships: rows e.lo, e.lo + 1 of the table, columns
// ec.lo, ec.lo + 1, with their strengths (AND = product) in Q1.30:
//   w = [(1-we)(1-wc), (1-we) wc, we (1-wc), we wc].
// Only we*wc is a rounded product; the other three follow from it exactly, so the strengths are
// non-negative and sum to exactly 1 (the weighted average needs no division, a constant table
// gives its constant bit-exactly). Computed once per controller and shared by its outputs.
struct FiringRules {
  std::uint8_t row = 0, col = 0;
  std::array<std::int32_t, 4> w{};  // Q1.30 raws
};
inline FiringRules fire(const Membership& e, const Membership& ec) {
  const std::int32_t w11 = (e.w * ec.w).raw();
  const std::int32_t we = e.w.raw(), wc = ec.w.raw();
  return {e.lo, ec.lo, {q30::one_raw - we - wc + w11, wc - w11, we - w11, w11}};
}

// Two-input inference over the 4 firing rules: sum of singleton * strength, one rounding
// (<= 0.5 LSB of Q16 from the exact weighted average of the rounded strengths).
// |singleton| <= 2^31 and the strengths sum to 2^30 (all >= 0): the 64-bit sum stays below 2^61.
inline q16 infer(const FuzzyOutput& out, const FiringRules& f) {
  const auto& r0 = out.rules[f.row];
  const auto& r1 = out.rules[f.row + 1u];
  const auto& s = out.singletons;
  const auto at = [&](const auto& row, unsigned j) { return s[static_cast<std::size_t>(row[j])].raw(); };
  using fx::detail::mac64;
  const std::int64_t acc = mac64(mac64(mac64(fx::detail::mul64(at(r0, f.col), f.w[0]), at(r0, f.col + 1u), f.w[1]),
                                       at(r1, f.col), f.w[2]),
                                 at(r1, f.col + 1u), f.w[3]);
  return q16::from_raw(fx::detail::sat32(fx::detail::shr_round(acc, 30)));
}

// The same for one output: infer(out, fire(e, ec)).
q16 infer(const FuzzyOutput& out, const Membership& e, const Membership& ec);

// One-input map (speed gain loop): singletons interpolated by the memberships of x.
q16 infer1(const std::array<q16, kTerms>& singletons, const Membership& x);

// Validates a rule table: every cell names a term 0..6.
constexpr bool rules_valid(const RuleTable& r) {
  for (const auto& row : r)
    for (auto t : row)
      if (t < NB || t > PB) return false;
  return true;
}

constexpr bool FuzzyAxis::set_points(const std::array<q16, kTerms>& p) {
  std::array<q30, kTerms - 1> inv{};
  for (std::size_t i = 0; i + 1 < kTerms; ++i) {
    const std::int64_t gap = std::int64_t{p[i + 1].raw()} - p[i].raw();  // Q16
    if (gap < (std::int64_t{1} << (16 - kInvShift))) return false;       // too narrow (or not increasing)
    if (gap > std::int64_t{INT32_MAX}) return false;
    // inv = 2^16/gap (value of 1/gap), stored as Q30 after dividing by 2^kInvShift:
    // raw = 2^(30+16-kInvShift) / gap, rounded.
    const std::int64_t num = std::int64_t{1} << (30 + 16 - kInvShift);
    inv[i] = q30::from_raw(static_cast<std::int32_t>((num + gap / 2) / gap));
  }
  points = p;
  inv_gap = inv;
  return true;
}

}  // namespace bf::control
