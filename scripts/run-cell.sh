#!/usr/bin/env bash
# The main job: builds beltforce and runs the simulated grinding cell end to end, writing
# traces, plots and a summary to out/ (the path is printed at the end).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh >/dev/null
cmake --preset release >/dev/null
cmake --build --preset release -j "$(nproc)" --target beltforce
OUT=${OUT:-out}
mkdir -p "$OUT"
./build/release/bin/beltforce step --out "$OUT"
echo "step-response table above; traces and plot in $OUT/"
