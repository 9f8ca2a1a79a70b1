#!/usr/bin/env bash
# Cortex-M7 instruction counts of the ATI sensing hot path (tests/ati/m7/ati_bench_main.cpp),
# exact per call, from the benchcount TCG plugin under qemu-system-arm -M mps2-an500.
#   tests/ati/run-m7-bench.sh [BOARD_BUILD_DIR]   (default build/qemu-mps2-an500)
# Needs a configured and built qemu-mps2-an500 tree (boards/qemu-mps2-an500/run-target-tests.sh
# makes one): it links against that tree's libbf_firmware.a, board objects and benchcount.so.
# Prints figures; asserts nothing about them (exit 0 unless the image fails).
set -euo pipefail
cd "$(dirname "$0")/../.."
BUILD=${1:-build/qemu-mps2-an500}
OUT=$BUILD/bin/ati_bench.elf
cmake --build "$BUILD" --target bf_firmware bf_cortex_m bf_board_qemu benchcount >/dev/null
CXX="arm-none-eabi-g++ -mcpu=cortex-m7 -mthumb -mfpu=fpv5-d16 -mfloat-abi=hard -ffunction-sections -fdata-sections \
  -fno-exceptions -fno-rtti -fno-threadsafe-statics -fno-use-cxa-atexit -O2 -DNDEBUG -std=c++20"
OBJ=$(mktemp --suffix=.o); trap 'rm -f "$OBJ"' EXIT
$CXX -I. -Wall -Wextra -Wconversion -Wshadow -Werror -c tests/ati/m7/ati_bench_main.cpp -o "$OBJ"
BOARD_OBJ=$(find "$BUILD/boards/qemu-mps2-an500/CMakeFiles/bf_board_qemu.dir" -name 'board.cpp.obj')
NO_HEAP=$(find "$BUILD/boards/qemu-mps2-an500/CMakeFiles" -name 'no_heap.cpp.obj' | head -1)
$CXX -nostartfiles -Wl,--gc-sections --specs=nano.specs -Llinker -Tlinker/mem_mps2_an500.ld \
  "$BOARD_OBJ" "$OBJ" $NO_HEAP -o "$OUT" "$BUILD/firmware/libbf_firmware.a" \
  -Wl,--whole-archive "$BUILD/boards/qemu-mps2-an500/libbf_cortex_m.a" -Wl,--no-whole-archive
PLUGIN=$BUILD/bin/benchcount.so
addr() { arm-none-eabi-nm "$OUT" | awk -v s="$1" '$3==s{print "0x"$1}'; }
LOG=$(mktemp); trap 'rm -f "$OBJ" "$LOG"' EXIT
qemu-system-arm -M mps2-an500 -nographic -monitor none -serial none -semihosting-config enable=on,target=native \
  -icount shift=0 -plugin "$PLUGIN,begin=$(addr bench_begin),end=$(addr bench_end),group=$(addr bench_group)" \
  -d plugin -D "$LOG" -kernel "$OUT" || { echo "run-m7-bench: image failed ($?)" >&2; cat "$LOG" >&2; exit 2; }
awk '
  /^benchcount: group/ {
    for (i = 1; i <= NF; i++) { split($i, kv, "="); v[kv[1]] = kv[2] }
    g = $3 + 0; n[g] = v["n"]; mn[g] = v["min"]; mx[g] = v["max"]; me[g] = v["mean"]; ng = g + 1
  }
  END {
    split("empty|ati::gages_to_wrench|WrenchLowpass (6 biquads)|one SG answer through AtiDriverCore|ati::prepare_calibration (start-up)", name, "|")
    printf "Cortex-M7 instructions per call (mps2-an500, benchcount), net of the empty bracket (%.1f):\n", me[0]
    printf "  %-42s %6s %8s %9s %8s\n", "group", "n", "min", "mean", "max"
    for (g = 1; g < ng; g++) printf "  %-42s %6d %8d %9.1f %8d\n", name[g + 1], n[g], mn[g] - mn[0], me[g] - me[0], mx[g] - mn[0]
  }' "$LOG"
