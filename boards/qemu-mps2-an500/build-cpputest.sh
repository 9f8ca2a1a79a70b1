#!/usr/bin/env bash
# Cross-builds CppUTest (+ CppUTestExt, without the IEEE754 plugin: newlib's fenv.h lacks FE_*)
# for Cortex-M7 from Debian's source package, into a cache dir (gitignored):
#   boards/qemu-mps2-an500/build-cpputest.sh [CACHE_DIR]
#   -> CACHE_DIR/cpputest-m7/{include,lib/libCppUTest.a,lib/libCppUTestExt.a}
# Built with -fno-exceptions -fno-rtti -DCPPUTEST_USE_STD_CPP_LIB=0 (the firmware's rules; the
# memory-leak detector stays on, so test images need a heap: see linker/mem_mps2_an500_test.ld).
# The platform layer is CppUTest's own Gcc one without fork/pthread/gettimeofday; the newlib
# system calls under it are boards/qemu-mps2-an500/syscalls.cpp (semihosting).
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/../.." && pwd)
CACHE=$(realpath -m "${1:-$ROOT/build/target-cache}")
OUT=$CACHE/cpputest-m7
CXX=${CXX_ARM:-arm-none-eabi-g++}
# CPPUTEST_USE_LONG_LONG: int64_t is long long on ARM (long on x86-64); without the long long
# overloads StringFrom(int64_t) is ambiguous. The same two defines are given to the test files
# (boards/qemu-mps2-an500/CMakeLists.txt): they change CppUTest's overload set.
FLAGS=(-mcpu=cortex-m7 -mthumb -mfpu=fpv5-d16 -mfloat-abi=hard -O2 -g -std=gnu++17
       -ffunction-sections -fdata-sections -fno-exceptions -fno-rtti -fno-threadsafe-statics
       -fno-use-cxa-atexit -DCPPUTEST_USE_STD_CPP_LIB=0 -DCPPUTEST_USE_LONG_LONG=1 -w)
STAMP="$CXX ${FLAGS[*]}"
if [ -f "$OUT/lib/libCppUTest.a" ] && [ -f "$OUT/lib/libCppUTestExt.a" ] && [ "$(cat "$OUT/flags" 2>/dev/null)" = "$STAMP" ]; then
  echo "$OUT"; exit 0
fi

SRC=$("$HERE/fetch-cpputest.sh" "$CACHE")
SRC=$(realpath "$SRC")
FLAGS+=(-I"$SRC/include")
OBJ=$CACHE/cpputest-m7-obj
rm -rf "$OBJ" "$OUT"; mkdir -p "$OBJ/core" "$OBJ/ext" "$OUT/lib"

core=("$SRC"/src/CppUTest/*.cpp "$SRC/src/Platforms/Gcc/UtestPlatform.cpp")
ext=()
for f in "$SRC"/src/CppUTestExt/*.cpp; do
  case $(basename "$f") in IEEE754ExceptionsPlugin.cpp|GTest.cpp) ;; *) ext+=("$f") ;; esac
done
compile() {  # compile DIR FILES...
  local d=$1; shift
  printf '%s\n' "$@" | xargs -P "${JOBS:-2}" -I{} sh -c \
    'f={}; exec "$0" "$@" -c "$f" -o "'"$d"'/$(basename "$f" .cpp).o"' "$CXX" "${FLAGS[@]}"
}
echo "build-cpputest: compiling ${#core[@]} + ${#ext[@]} files from $SRC" >&2
compile "$OBJ/core" "${core[@]}"
compile "$OBJ/ext" "${ext[@]}"
arm-none-eabi-ar rcs "$OUT/lib/libCppUTest.a" "$OBJ"/core/*.o
arm-none-eabi-ar rcs "$OUT/lib/libCppUTestExt.a" "$OBJ"/ext/*.o
cp -r "$SRC/include" "$OUT/include"
echo "$STAMP" > "$OUT/flags"
echo "$OUT"
