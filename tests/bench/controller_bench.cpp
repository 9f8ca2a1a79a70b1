// ns per full controller step (speed gain + FC1 + FC2 + PID, fixed point) next to fuzzylite evaluating
// the same two fuzzy systems (the FLL the firmware exports, TSK) on the same (e, ec) sequence, in the
// same run; prints the ratios at the end. Inputs are the worst case: |e| >= delta_on, FC2 every step.
//   BM_ControllerStep       the firmware's whole per-cycle work
//   BM_FirmwareFis          the firmware's FC1 + FC2 inference only (4 fuzzify, 5 infer)
//   BM_FuzzyliteFis         fuzzylite: FC1 and FC2 engines, set e/ec, process, read the 5 outputs
#include <benchmark/benchmark.h>
#include <fl/Headers.h>

#include <cstdint>
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "firmware/control/defaults.hpp"
#include "host-tools/lib/fll/fll_export.hpp"

namespace {

using bf::fx::q16;

struct Cycle {
  q16 f_ref, f_meas, e, ec;
};

const bf::control::FuzzyPidConfig& cfg() {
  static const auto c = bf::control::default_fuzzy_pid_config();
  return c;
}

const std::vector<Cycle>& cycles() {
  static const std::vector<Cycle> v = [] {
    std::vector<Cycle> in(1024);
    std::uint32_t x = 2024;
    q16 e_prev{};
    for (auto& c : in) {
      x = x * 1664525u + 1013904223u;
      const double r = (x >> 8) / 16777216.0;
      const double e = (r < 0.5 ? -1 : 1) * (cfg().delta_on.to_double() + 14 * (r < 0.5 ? 2 * r : 2 * r - 1));
      c.f_ref = q16::from_int(20);
      c.f_meas = c.f_ref - q16::from_double(e);
      c.e = c.f_ref - c.f_meas;
      c.ec = c.e - e_prev;
      e_prev = c.e;
    }
    return in;
  }();
  return v;
}

void BM_ControllerStep(benchmark::State& state) {
  const auto sg = bf::control::default_speed_gain_config();
  bf::control::FuzzyPidState st{};
  const auto& in = cycles();
  std::size_t k = 0;
  for (auto _ : state) {
    const Cycle& c = in[k++ & 1023u];
    const q16 lim = bf::control::correction_limit(sg, c.f_ref - c.f_meas);
    auto o = bf::control::update(cfg(), st, c.f_ref, c.f_meas, lim);
    benchmark::DoNotOptimize(o);
  }
}
BENCHMARK(BM_ControllerStep)->Unit(benchmark::kNanosecond);

void BM_FirmwareFis(benchmark::State& state) {
  const auto& c = cfg();
  const auto& in = cycles();
  std::size_t k = 0;
  for (auto _ : state) {
    const Cycle& y = in[k++ & 1023u];
    const auto m1e = bf::control::fuzzify(c.fc1_e, y.e), m1c = bf::control::fuzzify(c.fc1_ec, y.ec);
    const auto m2e = bf::control::fuzzify(c.fc2_e, y.e), m2c = bf::control::fuzzify(c.fc2_ec, y.ec);
    q16 out[5] = {bf::control::infer(c.dkp, m1e, m1c), bf::control::infer(c.dki, m1e, m1c), bf::control::infer(c.dkd, m1e, m1c),
                  bf::control::infer(c.lambda_p, m2e, m2c), bf::control::infer(c.lambda_d, m2e, m2c)};
    benchmark::DoNotOptimize(out);
  }
}
BENCHMARK(BM_FirmwareFis)->Unit(benchmark::kNanosecond);

void BM_FuzzyliteFis(benchmark::State& state) {
  std::unique_ptr<fl::Engine> fc1(fl::FllImporter().fromString(bf::fll::export_fll(cfg(), bf::fll::Fis::Fc1)));
  std::unique_ptr<fl::Engine> fc2(fl::FllImporter().fromString(bf::fll::export_fll(cfg(), bf::fll::Fis::Fc2)));
  fl::InputVariable *e1 = fc1->getInputVariable("e"), *ec1 = fc1->getInputVariable("ec");
  fl::InputVariable *e2 = fc2->getInputVariable("e"), *ec2 = fc2->getInputVariable("ec");
  fl::OutputVariable* outs[5] = {fc1->getOutputVariable("dkp"), fc1->getOutputVariable("dki"), fc1->getOutputVariable("dkd"),
                                 fc2->getOutputVariable("lambda_p"), fc2->getOutputVariable("lambda_d")};
  const auto& in = cycles();
  std::size_t k = 0;
  for (auto _ : state) {
    const Cycle& y = in[k++ & 1023u];
    const double e = y.e.to_double(), ec = y.ec.to_double();
    e1->setValue(e);
    ec1->setValue(ec);
    e2->setValue(e);
    ec2->setValue(ec);
    fc1->process();
    fc2->process();
    double out[5];
    for (int i = 0; i < 5; ++i) out[i] = outs[i]->getValue();
    benchmark::DoNotOptimize(out);
  }
}
BENCHMARK(BM_FuzzyliteFis)->Unit(benchmark::kNanosecond);

// Console output as usual, plus the per-iteration CPU times kept for the ratios (CPU time: on a loaded
// shared machine wall time includes other processes' slices).
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  RatioReporter() : benchmark::ConsoleReporter(OO_None) {}  // plain text: the output goes to CI logs
  std::map<std::string, double> ns, wall;
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const auto& r : runs)
      if (r.run_type == Run::RT_Iteration && !r.error_occurred) {
        ns[r.run_name.function_name] = r.GetAdjustedCPUTime();
        wall[r.run_name.function_name] = r.GetAdjustedRealTime();
      }
    ConsoleReporter::ReportRuns(runs);
  }
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  RatioReporter rep;
  benchmark::RunSpecifiedBenchmarks(&rep);
  benchmark::Shutdown();
  const double step = rep.ns["BM_ControllerStep"], fis = rep.ns["BM_FirmwareFis"], fl = rep.ns["BM_FuzzyliteFis"];
  if (step > 0 && fl > 0)
    std::printf("\nCPU time: fuzzylite FC1+FC2 %.0f ns vs firmware full step %.1f ns: the full step is %.1fx faster (target >= 20x)\n", fl, step,
                fl / step);
  const double wstep = rep.wall["BM_ControllerStep"], wfl = rep.wall["BM_FuzzyliteFis"];
  if (wstep > 0 && wfl > 0)
    std::printf("wall time: fuzzylite FC1+FC2 %.0f ns vs firmware full step %.1f ns: %.1fx\n", wfl, wstep, wfl / wstep);
  if (fis > 0 && fl > 0)
    std::printf("CPU time: fuzzylite FC1+FC2 %.0f ns vs firmware FC1+FC2 inference %.1f ns: %.1fx faster\n", fl, fis, fl / fis);
  return 0;
}
