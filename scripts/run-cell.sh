#!/usr/bin/env bash
# The main job: builds beltforce and runs the simulated grinding cell end to end — the firmware's
# cell loop between a robot, sensor and grinding-process model, every controller on the same blade
# pass — plus the paper's Fig. 8 step-response comparison and the short controller bench (sim bench
# --short, docs/bench.md). Traces, plots and a summary go to out/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh >/dev/null
cmake --preset release >/dev/null
cmake --build --preset release -j "$(nproc)" --target beltforce
OUT=${OUT:-out}
mkdir -p "$OUT"
echo "== Fig. 8: step response to 15 N (docs/controller.md)"
./build/release/bin/beltforce step --out "$OUT"
echo
echo "== the grinding cell (docs/cell-simulation.md)"
./build/release/bin/beltforce sim cell --scenario host-tools/scenarios/default.scn --out "$OUT/cell"
echo
echo "== a PLC writes F_ref 15 -> 20 N over CAN at 2.0 s (SDO to the runtime's CANopen node; docs/cell-simulation.md)"
./build/release/bin/beltforce sim cell --scenario host-tools/scenarios/fref-change.scn --out "$OUT/cell-fref"
echo
echo "== the same pass over 20 seeds: one run is one draw of the disturbances (docs/cell-simulation.md)"
./build/release/bin/beltforce sim sweep --scenario host-tools/scenarios/default.scn --seeds 20 \
  --controllers dual,traditional --out "$OUT/cell"
echo
echo "== the controller bench, short: 6 families of realistic.scn (with passes_3: the learned feedforward on three passes), PIDs tuned on training seeds 1-3, tested on 101-105 (docs/bench.md; the full bench: sim bench)"
./build/release/bin/beltforce sim bench --short --out "$OUT/bench"
echo
echo "Results: $OUT/cell/summary.md, $OUT/cell/sweep.md, $OUT/cell-fref/summary.md, $OUT/bench/bench.md, plots $OUT/cell/*.png, $OUT/cell-fref/*.png, $OUT/bench/bench-rms.svg and $OUT/step.png"
