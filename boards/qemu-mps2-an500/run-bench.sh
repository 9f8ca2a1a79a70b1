#!/usr/bin/env bash
# Exact guest-instruction counts per call of each benchmark group in bench.elf, counted by the
# benchcount TCG plugin under qemu-system-arm -M mps2-an500 (-icount shift=0: deterministic).
#   run-bench.sh BENCH_ELF BENCHCOUNT_SO [STEP_BUDGET [FULL_BUDGET [PARSE_BUDGET]]]
# Prints one line per group, net of the empty bracket (group 0), and fails when
#   * the worst-case control step of issue 8 (group 2, "core": gravity compensation + belt-frame
#     transform (sensing::compensate) + the speed gain limit (control::correction_limit) + FC1 +
#     FC2 + PID + output clamp (control::update)) exceeds STEP_BUDGET (default 2000: the target), or
#   * the worst-case full cell step (group 1: sensing::compensate + app::step in FORCE, i.e. also
#     command, supervisor, state machine, selection, rotation into the correction frame and the
#     POSCORR limiter) exceeds FULL_BUDGET (default: not checked), or
#   * parsing the full RSI 3 packet (group 9, rsi::parse_rob of 464 bytes) exceeds PARSE_BUDGET
#     (default: not checked).
set -euo pipefail
ELF=$1; PLUGIN=$2; BUDGET=${3:-2000}; FULL_BUDGET=${4:-0}; PARSE_BUDGET=${5:-0}
QEMU=${BF_QEMU_ARM:-qemu-system-arm}
addr() { arm-none-eabi-nm "$ELF" | awk -v s="$1" '$3==s{print "0x"$1}'; }
B=$(addr bench_begin); E=$(addr bench_end); G=$(addr bench_group)
[ -n "$B" ] && [ -n "$E" ] && [ -n "$G" ] || { echo "run-bench: markers missing in $ELF" >&2; exit 2; }
LOG=$(mktemp); trap 'rm -f "$LOG"' EXIT
set +e
"$QEMU" -M mps2-an500 -nographic -monitor none -serial none -semihosting-config enable=on,target=native \
  -icount shift=0 -plugin "$PLUGIN,begin=$B,end=$E,group=$G" -d plugin -D "$LOG" -kernel "$ELF"
rc=$?
set -e
[ $rc -eq 0 ] || { echo "run-bench: image exited with $rc" >&2; cat "$LOG" >&2; exit 2; }
awk -v budget="$BUDGET" -v full_budget="$FULL_BUDGET" -v parse_budget="$PARSE_BUDGET" '
  /^benchcount: group/ {
    for (i = 1; i <= NF; i++) { split($i, kv, "="); v[kv[1]] = kv[2] }
    g = $3 + 0; sub(":", "", g); n[g] = v["n"]; mn[g] = v["min"]; mx[g] = v["max"]; me[g] = v["mean"]; ng = g + 1
  }
  END {
    split("empty bracket|full step: compensate + app::step (FORCE)|core: compensate+correction_limit+update|control::update (FC1+FC2+PID+clamp)|sensing::compensate (gravity + belt frame)|  of which R(A,B,C): sensing::rot_from_pose|  of which one fx::sincos_deg|control::correction_limit (speed gain)|app::step alone (FORCE)|rsi::parse_rob (full RSI 3 packet, 464 B)|rsi::format_sen (reply with RKorr)|full step, learned feedforward on (2nd pass)", name, "|")
    if (ng < 12) { print "run-bench: expected 12 groups, got " ng; exit 2 }
    base = me[0]
    printf "Cortex-M7 instructions per call (mps2-an500, benchcount plugin), net of the empty bracket (%.1f):\n", base
    printf "  %-52s %6s %8s %8s %8s\n", "group", "n", "min", "mean", "max"
    for (g = 1; g < ng; g++)
      printf "  %-52s %6d %8d %8.1f %8d\n", name[g + 1], n[g], mn[g] - mn[0], me[g] - base, mx[g] - mn[0]
    fail = 0
    core = mx[2] - mn[0]
    if (core > budget) { printf "FAIL: worst control step (group 2) %d > budget %d instructions\n", core, budget; fail = 1 }
    else printf "ok: worst control step (group 2) %d <= budget %d instructions (%.1f%% of budget)\n", core, budget, 100 * core / budget
    full = mx[1] - mn[0]
    if (full_budget > 0) {
      if (full > full_budget) { printf "FAIL: worst full cell step (group 1) %d > budget %d instructions\n", full, full_budget; fail = 1 }
      else printf "ok: worst full cell step (group 1) %d <= budget %d instructions (%.1f%% of budget)\n", full, full_budget, 100 * full / full_budget
    }
    parse = mx[9] - mn[0]
    if (parse_budget > 0) {
      if (parse > parse_budget) { printf "FAIL: RSI parse of the full packet (group 9) %d > budget %d instructions\n", parse, parse_budget; fail = 1 }
      else printf "ok: RSI parse of the full packet (group 9) %d <= budget %d instructions (%.1f%% of budget)\n", parse, parse_budget, 100 * parse / parse_budget
    }
    exit fail
  }' "$LOG"
