#!/usr/bin/env bash
# Coverage-guided fuzzing of the inputs that cross a trust boundary (tests/fuzz, libFuzzer with
# ASan + UBSan, clang-14; docs/fuzzing.md):
#   fuzz_rsi_parser    the robot's UDP datagram into the RSI parser (dictionary rsi_parser.dict)
#   fuzz_udp_stack     an Ethernet frame of any length into the MCU's ARP/IPv4/UDP stack
#   fuzz_can_tunnel    a CAN-tunnel datagram (emulated board, host bridge)
#   fuzz_param_record  a parameter record from flash or file
#   fuzz_rsi_link      the whole RSI link: a sequence of datagrams in, the replies out (rsi_link.dict)
#   fuzz_param_node    the CANopen parameter node: a sequence of CAN frames (NMT, SDO) in
#   fuzz_ati_driver    the ATI NETCANOEM driver: frame sequences on a virtual clock
#   fuzz_calib_csv     the calibration CSV reader (calib_csv.dict)
#   fuzz_scenario      the cell-simulation scenario reader (scenario.dict)
#   fuzz_param_value   the `beltforce param` value parser (param_value.dict)
# Usage: scripts/fuzz.sh [SECONDS]   each target runs SECONDS (default 60) from its corpus: the
#        checked-in seeds (tests/fuzz/corpus/<t>), the encoder-made seeds (fuzz_seeds) and what
#        earlier runs here kept (build/fuzz/corpus/<t>). Prints executions, coverage and corpus size
#        per target; a crash or an invariant broken fails the script and leaves the input in
#        build/fuzz/crashes/<t>/.
#        scripts/fuzz.sh --replay   only runs every corpus input once (what test-all.sh does first)
set -euo pipefail
cd "$(dirname "$0")/.."
SECS=${1:-60}
command -v clang++-14 >/dev/null || { echo "fuzz: clang-14 missing (scripts/setup.sh)" >&2; exit 1; }
[ -f /usr/lib/llvm-14/lib/libFuzzer.a ] || { echo "fuzz: libfuzzer-14-dev missing (scripts/setup.sh)" >&2; exit 1; }
[ -f build/fuzz/CMakeCache.txt ] || cmake --preset fuzz >/dev/null
TARGETS=(rsi_parser udp_stack can_tunnel param_record rsi_link param_node ati_driver calib_csv scenario param_value)
# only the fuzz programs (and the libraries they link), not every firmware library of the tree
cmake --build build/fuzz -j "${JOBS:-$(nproc)}" --target fuzz_seeds "${TARGETS[@]/#/fuzz_}" >/dev/null
build/fuzz/bin/fuzz_seeds build/fuzz/seeds >/dev/null
rc=0
printf '| target | executions | exec/s | coverage (edges) | features | corpus | result |\n|---|---|---|---|---|---|---|\n'
for t in "${TARGETS[@]}"; do
  corpus=build/fuzz/corpus/$t crashes=build/fuzz/crashes/$t
  mkdir -p "$corpus" "$crashes"
  dict=(); [ -f tests/fuzz/$t.dict ] && dict=(-dict=tests/fuzz/$t.dict)
  seeds=(); [ -d build/fuzz/seeds/$t ] && seeds+=(build/fuzz/seeds/$t)  # fuzz_seeds writes the firmware targets' only
  [ -d tests/fuzz/corpus/$t ] && seeds+=(tests/fuzz/corpus/$t)
  log=build/fuzz/$t.log
  if [ "$SECS" = --replay ]; then
    args=(-runs=0)
  else
    args=(-max_total_time="$SECS")
  fi
  if build/fuzz/bin/fuzz_$t "${args[@]}" -print_final_stats=1 -artifact_prefix="$crashes/" "${dict[@]}" "$corpus" "${seeds[@]}" >"$log" 2>&1; then
    result=ok
  else
    result="FAILED (input in $crashes, log $log)"; rc=1
  fi
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  cov=$(grep -oE 'cov: [0-9]+' "$log" | tail -1 | cut -d' ' -f2)
  ft=$(grep -oE 'ft: [0-9]+' "$log" | tail -1 | cut -d' ' -f2)
  printf '| %s | %s | %s | %s | %s | %s | %s |\n' "fuzz_$t" "${execs:-?}" "${rate:-?}" "${cov:-?}" "${ft:-?}" "$(ls "$corpus" | wc -l)" "$result"
done
exit $rc
