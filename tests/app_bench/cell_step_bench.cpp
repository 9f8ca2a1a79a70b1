// Host cost of one cell cycle. Prints figures; asserts nothing about time.
#include <benchmark/benchmark.h>

#include <string>

#include "firmware/app/cell_config_check.hpp"
#include "firmware/app/cell_loop.hpp"

using namespace bf;
using namespace bf::app;

namespace {

// FORCE state on a tilted belt frame, force walking through the FC2 region and back.
void BM_CellStepForce(benchmark::State& state) {
  CellConfig cfg = default_cell_config();
  cfg.gravity.belt_abc_deg = {fx::q16::from_int(10), fx::q16::from_int(80), fx::q16::from_int(-170)};
  if (validate(cfg) != Fault::None) {
    state.SkipWithError("config does not validate");
    return;
  }
  const CellModel m = prepare(cfg);
  CellLoopState s;
  init(cfg, s);
  CellInputs in;
  in.force.health = {true, 1000, 0, false};
  in.command = {CommandKind::Enable, q16::one()};
  step(cfg, m, s, in);
  in.command = {CommandKind::Approach, {}};
  step(cfg, m, s, in);
  in.command = {};
  in.force.belt[2] = q16::from_int(5);
  step(cfg, m, s, in);
  int k = 0;
  for (auto _ : state) {
    in.force.belt[2] = q16::from_int(5 + (k % 23));  // 5..27 N: |e| up to 10 N, FC2 on and off
    ++k;
    const CellOutputs o = step(cfg, m, s, in);
    benchmark::DoNotOptimize(o);
    if (s.sm.state != CellState::Force) {  // keep it in FORCE (the envelope may fill)
      init(cfg, s);
      s.sm = {CellState::Force, true, false};
    }
  }
}
BENCHMARK(BM_CellStepForce);

}  // namespace

BENCHMARK_MAIN();
