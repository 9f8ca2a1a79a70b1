// fuzzylite as the oracle for the firmware's fuzzy inference: the FLL that `beltforce fuzzy export-fll`
// writes (host-tools/lib/fll) is loaded into fuzzylite 6 and every output is compared with the
// firmware's fixed-point fuzzify()/infer() on a dense grid reaching 1.5x beyond both domains, plus the
// peaks and one LSB either side of them. Bound: max |firmware - fuzzylite| <= 0.5 % of the output's
// span (max - min singleton); the figures found are printed.
// A second test drives the real CLI (export-fll and eval) and compares its text with fuzzylite too.
// fuzzylite is GPL: linked into this test program only, never into bf_firmware, bf_host or beltforce.
#include <fl/Headers.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "firmware/control/defaults.hpp"
#include "host-tools/lib/fll/fll_export.hpp"
#include "tests/host/run_command.hpp"

#include <CppUTest/TestHarness.h>
#include <CppUTest/TestMemoryAllocator.h>
#include <CppUTest/MemoryLeakDetector.h>

using namespace bf;
using fx::q16;

namespace {

std::unique_ptr<fl::Engine> load(const std::string& fll) {
  std::unique_ptr<fl::Engine> eng(fl::FllImporter().fromString(fll));
  std::string status;
  if (!eng->isReady(&status)) FAIL(("fuzzylite engine not ready: " + status).c_str());
  return eng;
}

struct OutputCheck {
  const char* name;
  const control::FuzzyOutput* table;
  double max_err = 0, at_e = 0, at_ec = 0;
  double span() const {
    double lo = 1e300, hi = -1e300;
    for (auto s : table->singletons) lo = std::min(lo, s.to_double()), hi = std::max(hi, s.to_double());
    return hi - lo;
  }
};

// Sample points of one axis: a uniform grid from -1.5x to +1.5x the domain, every base point and one
// LSB either side of it.
std::vector<q16> samples(const control::FuzzyAxis& a, int steps) {
  std::vector<q16> v;
  const double lo = a.points[0].to_double() * 1.5, hi = a.points[6].to_double() * 1.5;
  for (int i = 0; i <= steps; ++i) v.push_back(q16::from_double(lo + (hi - lo) * i / steps));
  for (auto p : a.points)
    for (int d = -1; d <= 1; ++d) v.push_back(p + q16::from_raw(d));
  return v;
}

void check_fis(fll::Fis which, std::vector<OutputCheck> outs, const control::FuzzyAxis& ae, const control::FuzzyAxis& aec,
               const char* label) {
  const auto cfg = control::default_fuzzy_pid_config();
  auto eng = load(fll::export_fll(cfg, which));
  fl::InputVariable* ve = eng->getInputVariable("e");
  fl::InputVariable* vec = eng->getInputVariable("ec");
  std::vector<fl::OutputVariable*> vo;
  for (auto& o : outs) vo.push_back(eng->getOutputVariable(o.name));
  long n = 0;
  for (q16 e : samples(ae, 240))
    for (q16 ec : samples(aec, 240)) {
      ve->setValue(e.to_double());
      vec->setValue(ec.to_double());
      eng->process();
      const control::Membership me = control::fuzzify(ae, e), mc = control::fuzzify(aec, ec);
      for (std::size_t k = 0; k < outs.size(); ++k) {
        const double fw = control::infer(*outs[k].table, me, mc).to_double();
        const double ref = vo[k]->getValue();
        CHECK(!std::isnan(ref));
        const double err = std::fabs(fw - ref);
        if (err > outs[k].max_err) outs[k].max_err = err, outs[k].at_e = e.to_double(), outs[k].at_ec = ec.to_double();
      }
      ++n;
    }
  std::printf("\n  fuzzylite oracle %s: %ld points (e x ec to 1.5x the domains)\n", label, n);
  for (const auto& o : outs) {
    std::printf("    %-8s max |firmware - fuzzylite| = %.3g (%.4f %% of span %.3g, %.2f LSB) at e=%g ec=%g\n", o.name,
                o.max_err, 100 * o.max_err / o.span(), o.span(), o.max_err * 65536, o.at_e, o.at_ec);
    CHECK(o.max_err <= 0.005 * o.span());
  }
}

// CppUTest's leak detector counts fuzzylite's lazily built singletons (its factories) as leaks of
// whichever test touches them first; they are not ours, so the detector is paused around fuzzylite.
struct PauseLeakDetection {
  PauseLeakDetection() { MemoryLeakWarningPlugin::saveAndDisableNewDeleteOverloads(); }
  ~PauseLeakDetection() { MemoryLeakWarningPlugin::restoreNewDeleteOverloads(); }
};

std::string run_cmd(const std::string& cmd) {
  const auto r = bf::testing::run_command(cmd, false);  // stdout is parsed
  CHECK_EQUAL(0, r.status);
  return r.output;
}

}  // namespace

TEST_GROUP(FuzzyliteOracle){};

TEST(FuzzyliteOracle, Fc1MatchesFirmware) {
  PauseLeakDetection pause;
  const auto cfg = control::default_fuzzy_pid_config();
  check_fis(fll::Fis::Fc1, {{"dkp", &cfg.dkp}, {"dki", &cfg.dki}, {"dkd", &cfg.dkd}}, cfg.fc1_e, cfg.fc1_ec, "FC1");
}

TEST(FuzzyliteOracle, Fc2MatchesFirmware) {
  PauseLeakDetection pause;
  const auto cfg = control::default_fuzzy_pid_config();
  check_fis(fll::Fis::Fc2, {{"lambda_p", &cfg.lambda_p}, {"lambda_d", &cfg.lambda_d}}, cfg.fc2_e, cfg.fc2_ec, "FC2");
}

// The shipped CLI: `fuzzy export-fll` prints what export_fll() returns, and `fuzzy eval` prints what
// fuzzylite computes from it (gains per eq. 15, FC2 per the switch rule of a fresh controller).
TEST(FuzzyliteOracle, CliEvalAgreesWithFuzzyliteOnTheCliExport) {
  PauseLeakDetection pause;
  const std::string bin = std::string(BF_BIN_DIR) + "/beltforce";
  const std::string fc1 = run_cmd(bin + " fuzzy export-fll fc1"), fc2 = run_cmd(bin + " fuzzy export-fll fc2");
  const auto cfg = control::default_fuzzy_pid_config();
  CHECK(fc1 == fll::export_fll(cfg, fll::Fis::Fc1));
  CHECK(fc2 == fll::export_fll(cfg, fll::Fis::Fc2));
  // A grid over FC2's domain and beyond, written to a file for eval's stdin.
  std::ostringstream in;
  std::vector<std::pair<double, double>> pts;
  for (int i = -30; i <= 30; ++i)
    for (int j = -16; j <= 16; ++j) {
      const double e = i * 0.9, ec = j * 1.7;
      pts.emplace_back(e, ec);
      in << e << "," << ec << "\n";
    }
  const std::string path = std::string(BF_BIN_DIR) + "/fuzzylite_oracle_eval_in.csv";
  {
    FILE* f = std::fopen(path.c_str(), "w");
    CHECK(f != nullptr);
    std::fputs(in.str().c_str(), f);
    std::fclose(f);
  }
  std::istringstream out(run_cmd(bin + " fuzzy eval < " + path));
  auto e1 = load(fc1), e2 = load(fc2);
  std::string line;
  std::size_t k = 0;
  double max_gain_err = 0;
  while (std::getline(out, line)) {
    double v[10];
    CHECK_EQUAL(10, std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf", &v[0], &v[1], &v[2], &v[3], &v[4],
                                &v[5], &v[6], &v[7], &v[8], &v[9]));
    CHECK(k < pts.size());
    DOUBLES_EQUAL(pts[k].first, v[0], 0.5 / 65536);
    DOUBLES_EQUAL(pts[k].second, v[1], 0.5 / 65536);
    for (auto* eng : {e1.get(), e2.get()}) {
      eng->getInputVariable("e")->setValue(v[0]);
      eng->getInputVariable("ec")->setValue(v[1]);
      eng->process();
    }
    const double dkp = e1->getOutputVariable("dkp")->getValue(), dki = e1->getOutputVariable("dki")->getValue(),
                 dkd = e1->getOutputVariable("dkd")->getValue();
    const bool on = std::fabs(v[0]) >= cfg.delta_on.to_double();
    const double lp = on ? e2->getOutputVariable("lambda_p")->getValue() : 1.0;
    const double ld = on ? e2->getOutputVariable("lambda_d")->getValue() : 1.0;
    const double tol = 0.005 * 0.8;  // 0.5 % of the smallest span used here (dkp: 0.8)
    DOUBLES_EQUAL(dkp, v[2], tol);
    DOUBLES_EQUAL(dki, v[3], tol);
    DOUBLES_EQUAL(dkd, v[4], tol);
    DOUBLES_EQUAL(lp, v[5], tol);
    DOUBLES_EQUAL(ld, v[6], tol);
    const double kp = std::clamp(cfg.base.kp.to_double() + lp * dkp, cfg.gain_min.kp.to_double(), cfg.gain_max.kp.to_double());
    const double ki = std::clamp(cfg.base.ki.to_double() + dki, cfg.gain_min.ki.to_double(), cfg.gain_max.ki.to_double());
    const double kd = std::clamp(cfg.base.kd.to_double() + ld * dkd, cfg.gain_min.kd.to_double(), cfg.gain_max.kd.to_double());
    max_gain_err = std::max({max_gain_err, std::fabs(kp - v[7]), std::fabs(ki - v[8]), std::fabs(kd - v[9])});
    ++k;
  }
  LONGS_EQUAL(pts.size(), k);
  std::printf("\n  beltforce fuzzy eval vs fuzzylite: %zu lines, max gain error %.3g\n", k, max_gain_err);
  CHECK(max_gain_err <= 0.005 * 0.8);
}
