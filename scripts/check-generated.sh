#!/usr/bin/env bash
# Drift check: regenerates docs/parameters.md and docs/beltforce.eds from the parameter table into
# a temporary directory and compares them with the committed files. Exits non-zero (and shows the
# difference) when they differ: run scripts/gen-params.sh and commit the result.
set -euo pipefail
cd "$(dirname "$0")/.."
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
scripts/gen-params.sh "$tmp" >/dev/null
status=0
for f in parameters.md beltforce.eds; do
  if [ ! -f "docs/$f" ]; then
    echo "check-generated: docs/$f is missing (run scripts/gen-params.sh)"; status=1; continue
  fi
  if ! diff -u "docs/$f" "$tmp/$f" > "$tmp/$f.diff"; then
    echo "check-generated: docs/$f differs from the parameter table (run scripts/gen-params.sh):"
    head -40 "$tmp/$f.diff"
    status=1
  else
    echo "check-generated: docs/$f matches the table"
  fi
done
exit $status
