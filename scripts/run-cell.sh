#!/usr/bin/env bash
# The main job: builds beltforce and runs the simulated grinding cell end to end — the firmware's
# cell loop between a robot, sensor and grinding-process model, every controller on the same blade
# pass — plus the paper's Fig. 8 step-response comparison. Traces, plots and a summary go to out/.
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
echo "== the same pass over 20 seeds: one run is one draw of the disturbances (docs/cell-simulation.md)"
./build/release/bin/beltforce sim sweep --scenario host-tools/scenarios/default.scn --seeds 20 \
  --controllers dual,traditional --out "$OUT/cell"
echo
echo "Results: $OUT/cell/summary.md, $OUT/cell/sweep.md, plots $OUT/cell/*.png and $OUT/step.png"
