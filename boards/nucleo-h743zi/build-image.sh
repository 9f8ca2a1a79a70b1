#!/usr/bin/env bash
# Configures and builds the nucleo-h743zi preset (scripts/test-all.sh calls this when executable):
# the production image as .elf/.bin/.hex with its size report; the build fails when the image is
# above its flash or RAM budget. Env: BF_NUCLEO_BUILD (build dir), JOBS.
set -euo pipefail
cd "$(dirname "$0")/../.."
BUILD=${BF_NUCLEO_BUILD:-$PWD/build/nucleo-h743zi}
cmake --preset nucleo-h743zi -B "$BUILD" >/dev/null
cmake --build "$BUILD" -j "${JOBS:-$(nproc)}" --target beltforce-nucleo
# Printed again (the build prints it only when it relinks).
boards/nucleo-h743zi/size-report.sh "$BUILD/bin/beltforce-nucleo.elf" \
  "$(sed -n 's/^BF_FLASH_BUDGET:STRING=//p' "$BUILD/CMakeCache.txt")" \
  "$(sed -n 's/^BF_RAM_BUDGET:STRING=//p' "$BUILD/CMakeCache.txt")"
ls -l "$BUILD"/bin/beltforce-nucleo.{elf,bin,hex}
