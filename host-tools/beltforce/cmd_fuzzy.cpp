// `beltforce fuzzy`: the firmware's fuzzy controllers seen from outside.
//   export-fll [fc1|fc2] [--out FILE]   FLL for fuzzylite describing exactly what FC1 / FC2 compute
//   eval [--header]                      reads "e,ec" lines on stdin, prints per line
//                                        e,ec,dkp,dki,dkd,lambda_p,lambda_d,kp,ki,kd
// eval runs the firmware's own fixed-point update() on a fresh controller primed so that this cycle
// sees exactly (e, ec): FC2 is on iff |e| >= delta_on (a fresh switch is off and the hysteresis keeps
// it off below delta_on), lambdas are 1 while it is off. Inputs are decimals, converted exactly
// (q16::ratio); outputs are the exact Q15.16 values in shortest decimal form.
#include <charconv>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <stdexcept>
#include <string>

#include "firmware/control/defaults.hpp"
#include "host-tools/beltforce/command.hpp"
#include "host-tools/lib/fll/fll_export.hpp"

namespace {

using bf::fx::q16;

// Decimal text ("-12.375", "3", "+0.5") to Q15.16, exactly rounded; throws on anything else.
q16 parse_decimal(const std::string& text) {
  std::size_t i = 0;
  while (i < text.size() && (text[i] == ' ' || text[i] == '\t')) ++i;
  bool neg = false;
  if (i < text.size() && (text[i] == '-' || text[i] == '+')) neg = text[i++] == '-';
  std::int64_t num = 0, den = 1;
  int digits = 0;
  bool dot = false, any = false;
  for (; i < text.size(); ++i) {
    const char ch = text[i];
    if (ch == '.' && !dot) {
      dot = true;
    } else if (ch >= '0' && ch <= '9') {
      any = true;
      if (num == 0 && ch == '0' && !dot) continue;
      if (digits >= 18) {  // further digits are below Q15.16's resolution by far
        if (!dot) throw std::invalid_argument("number too large: '" + text + "'");
        continue;
      }
      num = num * 10 + (ch - '0');
      ++digits;
      if (dot) den *= 10;
    } else if (ch == ' ' || ch == '\t' || ch == '\r') {
      break;
    } else {
      throw std::invalid_argument("not a decimal number: '" + text + "'");
    }
  }
  for (; i < text.size(); ++i)
    if (text[i] != ' ' && text[i] != '\t' && text[i] != '\r') throw std::invalid_argument("not a decimal number: '" + text + "'");
  if (!any) throw std::invalid_argument("not a decimal number: '" + text + "'");
  return q16::ratio(neg ? -num : num, den);
}

std::string num(q16 v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v.to_double());
  return std::string(buf, r.ptr);
}

int usage(FILE* out) {
  std::fprintf(out,
               "usage: beltforce fuzzy export-fll [fc1|fc2] [--out FILE]\n"
               "       beltforce fuzzy eval [--header] < lines of \"e,ec\"\n"
               "export-fll writes the fuzzylite FLL of FC1 (default) or FC2 of the default configuration.\n"
               "eval prints e,ec,dkp,dki,dkd,lambda_p,lambda_d,kp,ki,kd per input line, computed by the\n"
               "firmware's fixed-point controller (FC2 on iff |e| >= delta_on, as from a fresh controller).\n");
  return out == stdout ? 0 : 2;
}

int export_fll(const bf::cli::Args& args) {
  bf::fll::Fis which = bf::fll::Fis::Fc1;
  std::string out;
  for (std::size_t i = 1; i < args.size(); ++i) {
    if (args[i] == "fc1") which = bf::fll::Fis::Fc1;
    else if (args[i] == "fc2") which = bf::fll::Fis::Fc2;
    else if (args[i] == "--out" && i + 1 < args.size()) out = args[++i];
    else return usage(stderr);
  }
  const std::string fll = bf::fll::export_fll(bf::control::default_fuzzy_pid_config(), which);
  if (out.empty()) {
    std::fwrite(fll.data(), 1, fll.size(), stdout);
  } else {
    std::ofstream f(out);
    f << fll;
    if (!f) throw std::runtime_error("cannot write " + out);
  }
  return 0;
}

int eval(const bf::cli::Args& args) {
  bool header = false;
  for (std::size_t i = 1; i < args.size(); ++i) {
    if (args[i] == "--header") header = true;
    else return usage(stderr);
  }
  const auto cfg = bf::control::default_fuzzy_pid_config();
  if (header) std::printf("e,ec,dkp,dki,dkd,lambda_p,lambda_d,kp,ki,kd\n");
  std::string line;
  long lineno = 0;
  while (std::getline(std::cin, line)) {
    ++lineno;
    if (line.find_first_not_of(" \t\r") == std::string::npos || line[line.find_first_not_of(" \t")] == '#') continue;
    const auto comma = line.find(',');
    if (comma == std::string::npos) throw std::invalid_argument("line " + std::to_string(lineno) + ": expected e,ec");
    q16 e, ec;
    try {
      e = parse_decimal(line.substr(0, comma));
      ec = parse_decimal(line.substr(comma + 1));
    } catch (const std::invalid_argument& ex) {
      throw std::invalid_argument("line " + std::to_string(lineno) + ": " + ex.what());
    }
    // Prime a fresh controller so this cycle's error is e and its change is ec: e_prev = e - ec, f_meas = 0.
    const std::int64_t e_prev = std::int64_t{e.raw()} - ec.raw();
    if (e_prev > INT32_MAX || e_prev < INT32_MIN)
      throw std::invalid_argument("line " + std::to_string(lineno) + ": e - ec outside Q15.16");
    bf::control::FuzzyPidState s{};
    s.primed = true;
    s.e_prev = q16::from_raw(static_cast<std::int32_t>(e_prev));
    const auto o = bf::control::update(cfg, s, e, q16::zero(), q16::max());
    std::printf("%s,%s,%s,%s,%s,%s,%s,%s,%s,%s\n", num(o.e).c_str(), num(o.ec).c_str(), num(o.dkp).c_str(),
                num(o.dki).c_str(), num(o.dkd).c_str(), num(o.lambda_p).c_str(), num(o.lambda_d).c_str(),
                num(o.gains.kp).c_str(), num(o.gains.ki).c_str(), num(o.gains.kd).c_str());
  }
  return 0;
}

int run_fuzzy(const bf::cli::Args& args) {
  if (args.empty()) return usage(stderr);
  if (args[0] == "--help" || args[0] == "-h") return usage(stdout);
  if (args[0] == "export-fll") return export_fll(args);
  if (args[0] == "eval") return eval(args);
  return usage(stderr);
}

const bf::cli::Registration reg{"fuzzy", "fuzzy rule bases: export-fll (fuzzylite FLL), eval (firmware outputs)", &run_fuzzy};

}  // namespace
