#!/usr/bin/env bash
# The firmware's ATI driver on the emulated Cortex-M7 against the host's NETCANOEM emulator, over
# the CAN tunnel (ctest can_tunnel_ati, label emulated-mcu):
#   QEMU ati_node.elf <-UDP-> beltforce can-bridge <-UDP-> beltforce sim sensor --can udp:...
#   1. the board tares in free air, then the host applies 20 N (Fz) / 5 N (Fx) at 2.0 s: 2500
#      tared samples at the product's 1 kHz poll, every one trusted, no fault latched; the means
#      over the last 625 are within 0.3 N of the load
#   2. a sensor that stops answering 3 s after its start: the board latches fault 101 (sensor_timeout)
#   run-can-tunnel-ati.sh ATI_NODE_ELF BELTFORCE_BIN
# Exit: 0 pass, 1 fail, 77 skipped. One QEMU at a time; every wait bounded; the processes
# started here are stopped by their PIDs on exit.
set -euo pipefail
ELF=$1; BELTFORCE=$2
[ -x "$BELTFORCE" ] || { echo "run-can-tunnel-ati: no host beltforce at $BELTFORCE (build the host preset): skipped"; exit 77; }
command -v qemu-system-arm >/dev/null || { echo "run-can-tunnel-ati: qemu-system-arm missing: skipped"; exit 77; }
DIR=$(mktemp -d)
QPID=; BPID=; SPID=
cleanup() {
  for p in $SPID $BPID $QPID; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  rm -rf "$DIR"
}
trap cleanup EXIT
fail() {
  echo "run-can-tunnel-ati: FAIL: $*"
  for f in "$DIR"/*.log; do echo "--- $(basename "$f"):"; cat "$f"; done
  exit 1
}

# run_once NAME SAMPLES SENSOR_DURATION_S: bridge, sensor (a bridge member once it greeted), then
# QEMU (it starts the driver once the bridge greeted it); waits (bounded) for QEMU to end.
run_once() {
  local name=$1 samples=$2 sensor_s=$3 port=$((40000 + RANDOM % 20000))
  "$BELTFORCE" can-bridge --listen 127.0.0.1:0 --peer 127.0.0.1:$port >"$DIR/$name-bridge.log" 2>&1 &
  BPID=$!
  for _ in $(seq 50); do grep -q "listening on" "$DIR/$name-bridge.log" && break; sleep 0.1; done
  local bridge
  bridge=$(sed -n 's/^can-bridge: listening on 127.0.0.1:\([0-9]*\)$/\1/p' "$DIR/$name-bridge.log")
  [ -n "$bridge" ] || fail "$name: bridge did not start"
  "$BELTFORCE" sim sensor --can udp:127.0.0.1:$bridge --load 5,0,20,0,0,0 --load-at 2.0 --noise 1.5 --duration "$sensor_s" \
    >"$DIR/$name-sensor.log" 2>&1 &
  SPID=$!
  for _ in $(seq 50); do grep -q "emulator on" "$DIR/$name-sensor.log" && break; sleep 0.1; done
  grep -q "emulator on" "$DIR/$name-sensor.log" || fail "$name: sensor emulator did not start"
  qemu-system-arm -M mps2-an500 -nographic -monitor none -serial none \
    -semihosting-config enable=on,target=native \
    -nic user,model=lan9118,hostfwd=udp:127.0.0.1:$port-10.0.2.15:47000 \
    -kernel "$ELF" -append "$samples" >"$DIR/$name-qemu.log" 2>&1 &
  QPID=$!
  for _ in $(seq 300); do kill -0 "$QPID" 2>/dev/null || break; sleep 0.1; done  # <= 30 s
  if kill -0 "$QPID" 2>/dev/null; then fail "$name: the board did not finish within 30 s"; fi
  wait "$QPID" && QRC=0 || QRC=$?
  QPID=
  for p in $SPID $BPID; do kill "$p" 2>/dev/null || true; wait "$p" 2>/dev/null || true; done
  SPID=; BPID=
  grep "ati-node:" "$DIR/$name-qemu.log" | tail -1
}
field() { sed -n "s/.* $2 \(-\{0,1\}[0-9]*\).*/\1/p" "$DIR/$1-qemu.log" | tail -1; }
near() { local v=$1 want=$2 tol=$3; [ "$v" -ge $((want - tol)) ] && [ "$v" -le $((want + tol)) ]; }

run_once load 2500 0
[ "$QRC" = 0 ] || fail "load: board exit status $QRC"
[ "$(field load trusted)" = 2500 ] || fail "load: not every sample trusted"
near "$(field load fz_mn)" 20000 300 || fail "load: Fz mean $(field load fz_mn) mN, want 20000 +- 300"
near "$(field load fx_mn)" 5000 300 || fail "load: Fx mean $(field load fx_mn) mN, want 5000 +- 300"

# the sensor answers for 3 s from its start, then falls silent: the board (booted after it) must
# have started the driver before (with 1 s a board that booted late on a loaded host found the
# sensor silent already and rightly latched 106, start-up failed, instead)
run_once silent 100000 3.0
grep -q "latched 101" "$DIR/silent-qemu.log" || fail "silent sensor: want fault 101 latched"
[ "$(field silent samples)" -ge 100 ] || fail "silent sensor: samples before the silence expected"
echo "run-can-tunnel-ati: PASS"
