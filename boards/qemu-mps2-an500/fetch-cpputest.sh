#!/usr/bin/env bash
# Fetches CppUTest's Debian source package into a cache dir (gitignored) so it can be
# cross-built for the Cortex-M7 target. Debian ships CppUTest for the host architecture only.
#   boards/qemu-mps2-an500/fetch-cpputest.sh [CACHE_DIR]   -> prints the unpacked source dir
# The deb-src entry is derived at run time from the system's own deb entries
# (/etc/apt/sources.list.d/debian.sources): a copy with "Types: deb-src" in a file of our own.
# The original file is never edited and no archive host name is written into the repo.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
CACHE=$(realpath -m "${1:-$ROOT/build/target-cache}")
mkdir -p "$CACHE/src"

existing=$(find "$CACHE/src" -maxdepth 2 -name CMakeLists.txt -path '*cpputest*' 2>/dev/null | head -1)
if [ -n "$existing" ]; then dirname "$existing"; exit 0; fi

SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
ORIG=/etc/apt/sources.list.d/debian.sources
OURS=/etc/apt/sources.list.d/beltforce-deb-src.sources
if ! grep -rqs '^Types:.*deb-src' /etc/apt/sources.list.d/ && ! grep -qs '^deb-src' /etc/apt/sources.list 2>/dev/null; then
  [ -r "$ORIG" ] || { echo "fetch-cpputest: $ORIG missing, cannot derive a deb-src entry" >&2; exit 1; }
  sed 's/^Types:[[:space:]]*deb[[:space:]]*$/Types: deb-src/' "$ORIG" | $SUDO tee "$OURS" >/dev/null
  echo "fetch-cpputest: wrote $OURS (deb-src copy of $ORIG)" >&2
  $SUDO apt-get update -qq >&2
elif ! apt-cache showsrc cpputest >/dev/null 2>&1 || [ -z "$(apt-cache showsrc cpputest 2>/dev/null)" ]; then
  $SUDO apt-get update -qq >&2
fi
command -v dpkg-source >/dev/null || { echo "fetch-cpputest: dpkg-dev missing (scripts/setup.sh)" >&2; exit 1; }
( cd "$CACHE/src" && apt-get source -qq cpputest >&2 )
existing=$(find "$CACHE/src" -maxdepth 2 -name CMakeLists.txt -path '*cpputest*' | head -1)
[ -n "$existing" ] || { echo "fetch-cpputest: no source unpacked in $CACHE/src" >&2; exit 1; }
dirname "$existing"
