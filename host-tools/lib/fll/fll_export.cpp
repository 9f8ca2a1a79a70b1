#include "host-tools/lib/fll/fll_export.hpp"

#include <charconv>
#include <sstream>
#include <vector>

namespace bf::fll {

namespace {

// Shortest decimal that parses back to exactly this double (every Q15.16 value is a double).
std::string num(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}
std::string num(fx::q16 v) { return num(v.to_double()); }

void input(std::ostringstream& o, const char* name, const char* what, const control::FuzzyAxis& a) {
  const auto& p = a.points;
  o << "InputVariable: " << name << "\n"
    << "  description: " << what << "\n"
    << "  enabled: true\n"
    << "  range: " << num(p[0]) << " " << num(p[6]) << "\n"
    << "  lock-range: true\n";
  for (int t = 0; t < static_cast<int>(control::kTerms); ++t) {
    const auto i = static_cast<std::size_t>(t);
    const fx::q16 left = t == 0 ? p[0] : p[i - 1], right = t == 6 ? p[6] : p[i + 1];
    o << "  term: " << term_name(t) << " Triangle " << num(left) << " " << num(p[i]) << " " << num(right) << "\n";
  }
}

void output(std::ostringstream& o, const char* name, const char* what, const control::FuzzyOutput& out) {
  fx::q16 lo = out.singletons[0], hi = out.singletons[0];
  for (auto s : out.singletons) {
    lo = fx::min_of(lo, s);
    hi = fx::max_of(hi, s);
  }
  o << "OutputVariable: " << name << "\n"
    << "  description: " << what << "\n"
    << "  enabled: true\n"
    << "  range: " << num(lo) << " " << num(hi) << "\n"
    << "  lock-range: false\n"
    << "  aggregation: none\n"
    << "  defuzzifier: WeightedAverage TakagiSugeno\n"
    << "  default: nan\n"
    << "  lock-previous: false\n";
  for (int t = 0; t < static_cast<int>(control::kTerms); ++t)
    o << "  term: " << term_name(t) << " Constant " << num(out.singletons[static_cast<std::size_t>(t)]) << "\n";
}

struct Out {
  const char* name;
  const char* what;
  const control::FuzzyOutput* table;
};

}  // namespace

const char* term_name(int t) {
  static const char* const names[] = {"NB", "NM", "NS", "ZO", "PS", "PM", "PB"};
  return t >= 0 && t < 7 ? names[t] : "??";
}

std::string export_fll(const control::FuzzyPidConfig& c, Fis which) {
  const bool fc1 = which == Fis::Fc1;
  const control::FuzzyAxis& ae = fc1 ? c.fc1_e : c.fc2_e;
  const control::FuzzyAxis& aec = fc1 ? c.fc1_ec : c.fc2_ec;
  std::vector<Out> outs;
  if (fc1) {
    outs = {{"dkp", "increment of Kp (eq. 15)", &c.dkp},
            {"dki", "increment of Ki (eq. 15)", &c.dki},
            {"dkd", "increment of Kd (eq. 15)", &c.dkd}};
  } else {
    outs = {{"lambda_p", "factor on dKp while FC2 is on (eq. 15)", &c.lambda_p},
            {"lambda_d", "factor on dKd while FC2 is on (eq. 15)", &c.lambda_d}};
  }
  std::ostringstream o;
  o << "Engine: beltforce_" << (fc1 ? "fc1" : "fc2") << "\n"
    << "  description: beltforce " << (fc1 ? "FC1 (Table 1)" : "FC2 (Table 2)")
    << " exported from the firmware configuration: zero-order TSK, product AND, weighted average\n";
  input(o, "e", "force error F_ref - F (N)", ae);
  input(o, "ec", "error change per control cycle e[k] - e[k-1] (N)", aec);
  for (const auto& out : outs) output(o, out.name, out.what, *out.table);
  o << "RuleBlock: " << (fc1 ? "fc1" : "fc2") << "\n"
    << "  description: one rule per cell of the 7x7 tables\n"
    << "  enabled: true\n"
    << "  conjunction: AlgebraicProduct\n"
    << "  disjunction: none\n"
    << "  implication: none\n"
    << "  activation: General\n";
  for (int i = 0; i < static_cast<int>(control::kTerms); ++i)
    for (int j = 0; j < static_cast<int>(control::kTerms); ++j) {
      o << "  rule: if e is " << term_name(i) << " and ec is " << term_name(j) << " then";
      for (std::size_t k = 0; k < outs.size(); ++k)
        o << (k ? " and " : " ") << outs[k].name << " is "
          << term_name(outs[k].table->rules[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)]);
      o << "\n";
    }
  return o.str();
}

}  // namespace bf::fll
