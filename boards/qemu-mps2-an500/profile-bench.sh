#!/usr/bin/env bash
# Where one benchmark group's instructions go, per function: runs bench.elf under the benchcount
# plugin with profile=GROUP (instructions counted per address inside that group's brackets) and
# folds the addresses into the image's functions (arm-none-eabi-nm -S). Inlined code counts to the
# function it was inlined into. Figures are per call (total / calls of the group).
#   profile-bench.sh BENCH_ELF BENCHCOUNT_SO GROUP
set -euo pipefail
ELF=$1; PLUGIN=$2; GROUP=$3
QEMU=${BF_QEMU_ARM:-qemu-system-arm}
addr() { arm-none-eabi-nm "$ELF" | awk -v s="$1" '$3==s{print "0x"$1}'; }
B=$(addr bench_begin); E=$(addr bench_end); G=$(addr bench_group)
TMP=$(mktemp -d); trap 'rm -rf "$TMP"' EXIT
"$QEMU" -M mps2-an500 -nographic -monitor none -serial none -semihosting-config enable=on,target=native \
  -icount shift=0 -plugin "$PLUGIN,begin=$B,end=$E,group=$G,profile=$GROUP,profout=$TMP/prof" -d plugin -D "$TMP/log" \
  -kernel "$ELF" > /dev/null
calls=$(awk -v g="$GROUP" '$1=="benchcount:" && $3==g":" {split($4, kv, "="); print kv[2]}' "$TMP/log")
arm-none-eabi-nm -SC --defined-only "$ELF" | awk '$3 ~ /^[tTwW]$/' > "$TMP/syms"
awk -v calls="$calls" '
  function hex(h,   i, v) { h = tolower(h); sub(/^0x/, "", h); v = 0
                            for (i = 1; i <= length(h); i++) v = v * 16 + index("0123456789abcdef", substr(h, i, 1)) - 1
                            return v }
  FNR == NR { s = hex($1); z = hex($2); name = $0; sub(/^[^ ]+ [^ ]+ [^ ]+ /, "", name)
              n++; lo[n] = s; hi[n] = s + z; nm[n] = name; next }
  { pc = hex($1); for (i = 1; i <= n; i++) if (pc >= lo[i] && pc < hi[i]) { c[nm[i]] += $2; break }
    if (i > n) c["?"] += $2; tot += $2 }
  END { printf "group %s: %d calls, %.1f instructions per call\n", '"$GROUP"', calls, tot / calls
        for (f in c) printf "%10.1f  %s\n", c[f] / calls, f }' "$TMP/syms" "$TMP/prof" | sort -k1,1 -g -r | head -40
