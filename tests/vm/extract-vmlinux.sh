#!/bin/bash
# usage: extract-vmlinux.sh BZIMAGE OUT
# Pulls the uncompressed ELF vmlinux out of an xz-compressed bzImage (Debian 6.1: CONFIG_KERNEL_XZ=y).
# qemu boots an ELF vmlinux directly through its PVH entry point, which skips the in-guest
# decompression: under TCG emulation that halves boot time.
set -euo pipefail
in=$1 out=$2
off=$(LC_ALL=C grep -aboP '\xfd7zXZ\x00' "$in" | head -1 | cut -d: -f1)
[ -n "$off" ] || { echo "extract-vmlinux: no xz stream in $in" >&2; exit 1; }
# the bzImage has trailing data after the xz stream: xz complains, the output is still complete
tail -c +$((off + 1)) "$in" | xz -dc --single-stream > "$out" 2>/dev/null || true
file "$out" | grep -q ELF || { echo "extract-vmlinux: no ELF extracted from $in" >&2; exit 1; }
