// Per-call cost of the gravity compensation path (see tests/gravity_bench/CMakeLists.txt).
#include <benchmark/benchmark.h>

#include <cstdint>

#include "firmware/fixed/trig.hpp"
#include "firmware/sensing/gravity_compensation.hpp"
#include "host-tools/lib/calib/identify.hpp"
#include "host-tools/lib/calib/simulate.hpp"

namespace {

using namespace bf;

std::int32_t next_raw(std::uint32_t& s) { return static_cast<std::int32_t>(s = s * 1664525u + 1013904223u); }

void BM_SinCosDeg(benchmark::State& st) {
  std::uint32_t s = 1;
  for (auto _ : st) benchmark::DoNotOptimize(fx::sincos_deg(q16::from_raw(next_raw(s))));
}
BENCHMARK(BM_SinCosDeg);

void BM_RotFromKukaAbc(benchmark::State& st) {
  std::uint32_t s = 2;
  for (auto _ : st)
    benchmark::DoNotOptimize(sensing::rot_from_kuka_abc(q16::from_raw(next_raw(s) >> 8), q16::from_raw(next_raw(s) >> 9),
                                                        q16::from_raw(next_raw(s) >> 8)));
}
BENCHMARK(BM_RotFromKukaAbc);

void BM_CompensateOneCycle(benchmark::State& st) {
  const sensing::GravityModel m = sensing::prepare(calib::to_config(calib::demo_params()));
  Wrench6 raw{{q16::from_int(3), q16::from_int(-2), q16::from_int(-40), q16::from_int(1), q16::zero(), q16::zero()}};
  std::uint32_t s = 3;
  for (auto _ : st) {
    Pose6 p;
    p.a = q16::from_raw(next_raw(s) >> 8);
    p.b = q16::from_raw(next_raw(s) >> 9);
    p.c = q16::from_raw(next_raw(s) >> 8);
    benchmark::DoNotOptimize(sensing::compensate(m, raw, p));
  }
}
BENCHMARK(BM_CompensateOneCycle);

void BM_Identify20Poses(benchmark::State& st) {
  const auto samples = calib::simulate_samples(calib::demo_params(), calib::SimOptions{});
  calib::IdentifyOptions o;
  o.leave_one_out = st.range(0) != 0;
  for (auto _ : st) benchmark::DoNotOptimize(calib::identify(samples, o));
}
BENCHMARK(BM_Identify20Poses)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
