#!/usr/bin/env bash
# The emulated board's flash store in a host file survives a restart (ctest flash_store_restart,
# label emulated-mcu): store_node.elf runs three times on the same file, one QEMU at a time.
#   1. blank file: nothing loaded (status 1, defaults: f_ref 15 N); save f_ref = 20 N
#   2. restart: the record loads (status 0), f_ref 20 N; save 21.5 N (the other sector)
#   3. restart: f_ref 21.5 N, sequence 2
#   4. both sectors' bytes flipped: the record is refused (not 0), the defaults (15 N) load
#   run-flash-store.sh STORE_NODE_ELF
set -euo pipefail
ELF=$1
command -v qemu-system-arm >/dev/null || { echo "run-flash-store: qemu-system-arm missing: skipped"; exit 77; }
DIR=$(mktemp -d); trap 'rm -rf "$DIR"' EXIT
FLASH=$DIR/flash.bin
board() {  # board ARGS...: one boot of the board, its output on stdout (bounded: 30 s)
  timeout 30 qemu-system-arm -M mps2-an500 -nographic -monitor none -serial none \
    -semihosting-config enable=on,target=native -kernel "$ELF" -append "$FLASH $*"
}
expect() {  # expect OUTPUT PATTERN
  echo "$1"
  grep -q "$2" <<<"$1" || { echo "run-flash-store: FAIL: want '$2'"; exit 1; }
}
expect "$(board 20000)" "load status 1 seq 0 f_ref_mn 15000"
expect "$(board 21500)" "load status 0 seq 1 f_ref_mn 20000"
expect "$(board)" "load status 0 seq 2 f_ref_mn 21500"
ls -l "$FLASH"
# Flip the first 64 bytes of both sectors (magic and header): no record survives.
python3 - "$FLASH" <<'PY'
import sys
p = sys.argv[1]
b = bytearray(open(p, 'rb').read())
for base in (0, 4096):
    for i in range(base, min(base + 64, len(b))):
        b[i] ^= 0x5A
open(p, 'wb').write(b)
PY
out=$(board)
echo "$out"
grep -q "load status 0 " <<<"$out" && { echo "run-flash-store: FAIL: a corrupt record loaded"; exit 1; }
expect "$out" "f_ref_mn 15000"
echo "run-flash-store: PASS"
