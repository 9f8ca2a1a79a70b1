// FLL (fuzzylite language) description of the firmware's fuzzy controllers FC1 and FC2, generated
// from a FuzzyPidConfig, so an external engine (fuzzylite, in the tests) can check the firmware.
//
// What it states, term for term what firmware/control/fuzzy.{hpp,cpp} computes:
//   * inputs e, ec with range = the axis' outer base points and lock-range: true (fuzzylite clamps the
//     value to the range, as fuzzify() clamps x);
//   * 7 terms NB..PB per input: Triangle(p[i-1], p[i], p[i+1]); the outer terms are shoulders written as
//     Triangle(p0, p0, p1) and Triangle(p5, p6, p6) (fuzzylite: membership 1 at x == b, and x never
//     leaves [p0, p6] because of the lock);
//   * outputs as zero-order Takagi-Sugeno: one Constant term per output term (the singletons),
//     aggregation none, defuzzifier WeightedAverage TakagiSugeno;
//   * rule block: conjunction AlgebraicProduct (AND = product), activation General, one rule per cell of
//     the 7x7 rule tables naming all outputs of that FIS.
// Values are written as the shortest decimals that read back as the exact Q15.16 values.
#pragma once

#include <string>

#include "firmware/control/fuzzy_pid.hpp"

namespace bf::fll {

enum class Fis {
  Fc1,  // inputs e, ec on FC1's domains; outputs dkp, dki, dkd (Table 1)
  Fc2,  // inputs e, ec on FC2's domains; outputs lambda_p, lambda_d (Table 2)
};

std::string export_fll(const control::FuzzyPidConfig& c, Fis which);

// Names used in the FLL (and by `beltforce fuzzy eval`): "NB".."PB".
const char* term_name(int t);

}  // namespace bf::fll
