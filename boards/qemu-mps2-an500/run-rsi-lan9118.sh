#!/usr/bin/env bash
# The RSI path on the emulated Cortex-M7: QEMU mps2-an500 runs rsi_node.elf (firmware/rsi +
# firmware/net on the LAN9118) behind QEMU user networking with a UDP host forward; the host's
# robot emulator runs a real-time RSI session against it and judges it (PASS/FAIL).
#   run-rsi-lan9118.sh RSI_NODE_ELF BELTFORCE_BIN [CYCLES] [CYCLE_MS]
# Exit status: the robot emulator's (0 PASS). The QEMU process started here is stopped by its PID.
set -euo pipefail
ELF=$1; BELTFORCE=$2; CYCLES=${3:-500}; CYCLE_MS=${4:-12}
PORT=${BF_RSI_HOSTPORT:-$((40000 + RANDOM % 20000))}
LOG=$(mktemp); trap 'kill "$QPID" 2>/dev/null || true; rm -f "$LOG"' EXIT
qemu-system-arm -M mps2-an500 -nographic -monitor none -serial none \
  -semihosting-config enable=on,target=native \
  -nic user,model=lan9118,hostfwd=udp:127.0.0.1:$PORT-10.0.2.15:49152 \
  -kernel "$ELF" >"$LOG" 2>&1 &
QPID=$!
for _ in $(seq 50); do grep -q "listening" "$LOG" && break; sleep 0.1; done
grep -q "listening" "$LOG" || { echo "run-rsi-lan9118: image did not start"; cat "$LOG"; exit 2; }
set +e
# Late answers are what TCG emulation on a loaded machine produces; the robot's Timeout decides.
timeout -k 5 120 "$BELTFORCE" sim robot --sensor 127.0.0.1:$PORT --cycles "$CYCLES" --cycle-ms "$CYCLE_MS" --timeout 100 --no-rt
rc=$?
set -e
echo "--- rsi_node (QEMU) says:"; cat "$LOG"
exit $rc
