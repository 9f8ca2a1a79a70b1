#!/usr/bin/env bash
# Regenerates the files derived from the parameter table (firmware/params/param_table.hpp):
#   docs/parameters.md   (beltforce param export-md)
#   docs/beltforce.eds   (beltforce param export-eds, CiA 306)
# Usage: scripts/gen-params.sh [OUT_DIR]   (default: docs/). Builds `beltforce` in $BF_BUILD_DIR
# (default build/host, configured with the host preset when missing).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-docs}
build=${BF_BUILD_DIR:-build/host}
if [ ! -f "$build/CMakeCache.txt" ]; then
  if [ "$build" = build/host ]; then cmake --preset host >/dev/null; else cmake --preset host -B "$build" >/dev/null; fi
fi
cmake --build "$build" --target beltforce -j "${JOBS:-2}" >/dev/null
mkdir -p "$out"
"$build/bin/beltforce" param export-md "$out/parameters.md"
"$build/bin/beltforce" param export-eds "$out/beltforce.eds"
echo "wrote $out/parameters.md $out/beltforce.eds"
