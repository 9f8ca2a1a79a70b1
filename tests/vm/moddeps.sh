#!/bin/bash
# usage: moddeps.sh MODDIR modname...  -> the .ko paths in load order (dependencies first)
# The kernel .deb ships no modules.dep, so read depends= from each module's .modinfo section.
# A module that is neither present nor built in is an error (exit 1), never silently skipped.
set -uo pipefail
MODDIR=$1; shift
declare -A seen
missing=0
resolve() {
  local n=${1//-/_} f deps d
  [[ -n ${seen[$n]:-} ]] && return; seen[$n]=1
  f=$(find "$MODDIR" \( -name "$n.ko*" -o -name "${n//_/-}.ko*" \) | head -1)
  if [[ -z $f ]]; then
    grep -qE "/($n|${n//_/-})\.ko" "$MODDIR/modules.builtin" || { echo "moddeps: MISSING module $1" >&2; missing=1; }
    return
  fi
  deps=$(objcopy -O binary --only-section=.modinfo "$f" /dev/stdout | tr '\0' '\n' | sed -n 's/^depends=//p' | tr , ' ')
  for d in $deps; do resolve "$d"; done
  echo "$f"
}
for m in "$@"; do resolve "$m"; done
exit $missing
