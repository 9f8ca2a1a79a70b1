// Host cost of the sensing hot path (see CMakeLists.txt). The M7 cost is not measured here.
#include <benchmark/benchmark.h>

#include <bit>
#include <cstdint>

#include "firmware/faults/faults.hpp"
#include "firmware/sensing/ati_calibration.hpp"
#include "firmware/sensing/ati_driver.hpp"
#include "firmware/sensing/biquad.hpp"
#include "host-tools/lib/emulators/ati_sensor_emulator.hpp"

namespace {

using namespace bf::sensing;
using namespace bf::sensing::ati;

RawCalibration mini45_raw() {
  RawCalibration r;
  const auto m = bf::emulators::mini45_matrix();
  for (std::size_t i = 0; i < 6; ++i)
    for (std::size_t j = 0; j < 6; ++j) r.matrix_bits[i][j] = std::bit_cast<std::uint32_t>(m[i][j]);
  return r;
}

void BM_PrepareCalibration(benchmark::State& st) {
  const RawCalibration raw = mini45_raw();
  Calibration cal;
  for (auto _ : st) {
    benchmark::DoNotOptimize(prepare_calibration(raw, cal));
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_PrepareCalibration);

void BM_GagesToWrench(benchmark::State& st) {
  Calibration cal;
  prepare_calibration(mini45_raw(), cal);
  GageBias bias;
  bias.q8 = {1200, -3400, 560, 4100, -750, 2300};
  RawGages g{1000, -2000, 3000, -4000, 5000, -6000};
  for (auto _ : st) {
    g[0] = static_cast<std::int16_t>(g[0] + 1);
    benchmark::DoNotOptimize(gages_to_wrench(cal, g, bias));
  }
}
BENCHMARK(BM_GagesToWrench);

void BM_WrenchLowpass(benchmark::State& st) {
  WrenchLowpass f;
  f.coeffs = design_butterworth_lowpass(30.0, 1000.0);
  bf::Wrench6 w;
  for (auto _ : st) {
    w[2] = w[2] + bf::q16::from_raw(977);
    benchmark::DoNotOptimize(lowpass_step(f, w));
  }
}
BENCHMARK(BM_WrenchLowpass);

// One SG request/answer through the driver core: request, frame 1, frame 2, validation,
// status/saturation/stuck checks, conversion, FIFO push and pop.
void BM_DriverSgAnswer(benchmark::State& st) {
  bf::FaultLog log;
  AtiDriverConfig cfg;
  cfg.stuck_samples = 0;
  AtiDriverCore core(cfg, log);
  core.start(0);
  // Walk the start-up with a quiet emulator (no bus timing) so the core is Running.
  bf::emulators::AtiEmulatorConfig ecfg;
  ecfg.model_bus_timing = false;
  ecfg.noise_rms_counts = 0;
  bf::emulators::AtiSensorEmulator emu(ecfg, [](double) { return bf::emulators::WrenchSi{1, 2, 3, 0.1, 0.2, 0.3}; });
  std::uint64_t t = 0;
  bf::hal::CanFrame f;
  for (int i = 0; i < 100 && core.state() != AtiState::Running; ++i, t += 100'000) {
    if (core.next_tx(t, f)) emu.on_frame(f, t);
    while (emu.next_due(t, f)) core.on_frame(f, t);
  }
  if (core.state() != AtiState::Running) {
    st.SkipWithError("driver did not start");
    return;
  }
  bf::hal::CanFrame f1, f2;
  emu.on_frame(request(kDefaultBaseId, Op::ReadSg), t);
  emu.next_due(t, f1);
  emu.next_due(t, f2);
  AtiSample s;
  for (auto _ : st) {
    t += 1'000'000;
    core.next_tx(t, f);
    core.on_frame(f1, t);
    core.on_frame(f2, t);
    benchmark::DoNotOptimize(core.pop(s));
  }
  if (core.stats().samples < st.iterations()) st.SkipWithError("samples were dropped");
}
BENCHMARK(BM_DriverSgAnswer);

}  // namespace

BENCHMARK_MAIN();
