#!/usr/bin/env bash
# Exact x86 instruction cost of one full controller step (speed gain + FC1 + FC2 + PID):
# runs `beltforce bench controller` under callgrind with two step counts and divides the difference
# in executed instructions by the difference in steps (set-up, input preparation and printing cancel).
# Usage: scripts/callgrind-step.sh [BUILD_DIR] [worst|typical] [BUDGET]   (default build/release, worst)
# With BUDGET, exits 1 when one step costs more instructions than that (callgrind counts are exact,
# so this is a deterministic check, unlike timings).
# Build first with the -O2 preset: cmake --preset release && cmake --build --preset release --target beltforce
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/release}
inputs=${2:-worst}
budget=${3:-}
bin=$build/bin/beltforce
[ -x "$bin" ] || { echo "no $bin (build the release preset's beltforce target first)" >&2; exit 2; }
command -v valgrind >/dev/null || { echo "valgrind not installed" >&2; exit 2; }
n1=20000 n2=120000
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
ir() {  # total instructions executed by one run
  valgrind --tool=callgrind --callgrind-out-file="$tmp/cg.$1" "$bin" bench controller --steps "$1" --inputs "$inputs" \
    >"$tmp/out.$1" 2>"$tmp/err.$1" || { cat "$tmp/err.$1" >&2; exit 1; }
  sed -n 's/^summary: *\([0-9]*\).*/\1/p;s/^totals: *\([0-9]*\).*/\1/p' "$tmp/cg.$1" | head -n1
}
i1=$(ir $n1)
i2=$(ir $n2)
per=$(( (i2 - i1) / (n2 - n1) ))
rem=$(( (i2 - i1) % (n2 - n1) ))
echo "callgrind: $n1 steps -> $i1 instructions, $n2 steps -> $i2 instructions"
printf 'instructions per full controller step (inputs %s, %s): %d.%03d\n' "$inputs" "$build" "$per" $(( rem * 1000 / (n2 - n1) ))
if [ -n "$budget" ] && [ $(( (i2 - i1) )) -gt $(( budget * (n2 - n1) )) ]; then
  echo "FAIL: $per instructions per step exceeds the budget of $budget" >&2
  exit 1
fi
