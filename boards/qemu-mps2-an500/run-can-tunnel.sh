#!/usr/bin/env bash
# CAN over the emulated board's LAN9118, end to end (ctest can_tunnel_echo, label emulated-mcu):
# QEMU mps2-an500 runs can_echo.elf behind QEMU user networking (UDP host forward 127.0.0.1:PORT
# -> 10.0.2.15:47000); `beltforce can-bridge` joins it to a host-side virtual bus; `beltforce
# can-ping` sends frames through the bridge and checks the board's answers (ID+1, same data).
#   1. garbage datagrams straight to the board's port: counted as malformed, never answered
#   2. 200 round trips: every one answered; the board reports malformed 3 (step 1), lost 0
#   3. a bridge that loses every 10th datagram towards the board: 90 of 100 answered, and the
#      board counts the 10 lost datagrams from the sequence numbers
#   4. CAN and RSI at once on the board's one stack (two local ports): 300 round trips, one per
#      10 ms, while the robot emulator runs 300 RSI cycles of 12 ms against the same image; every frame and every
#      RSI packet answered (late RSI replies under TCG are printed, not judged here: that is
#      run-rsi-lan9118.sh's job)
#   run-can-tunnel.sh CAN_ECHO_ELF BELTFORCE_BIN
# Exit: 0 pass, 1 fail, 77 skipped (no beltforce built). Every wait is bounded; the processes
# started here (QEMU, bridge) are stopped by their PIDs on exit.
set -euo pipefail
ELF=$1; BELTFORCE=$2
[ -x "$BELTFORCE" ] || { echo "run-can-tunnel: no host beltforce at $BELTFORCE (build the host preset): skipped"; exit 77; }
command -v qemu-system-arm >/dev/null || { echo "run-can-tunnel: qemu-system-arm missing: skipped"; exit 77; }
PORT=${BF_CAN_HOSTPORT:-$((40000 + RANDOM % 20000))}
RPORT=$((PORT == 59999 ? 40000 : PORT + 1))
DIR=$(mktemp -d)
QPID=; BPID=
cleanup() {
  [ -n "$BPID" ] && kill "$BPID" 2>/dev/null || true
  [ -n "$QPID" ] && kill "$QPID" 2>/dev/null || true
  wait 2>/dev/null || true
  rm -rf "$DIR"
}
trap cleanup EXIT
fail() { echo "run-can-tunnel: FAIL: $*"; echo "--- can_echo (QEMU) says:"; cat "$DIR/qemu.log"; exit 1; }

qemu-system-arm -M mps2-an500 -nographic -monitor none -serial none \
  -semihosting-config enable=on,target=native \
  -nic user,model=lan9118,hostfwd=udp:127.0.0.1:$PORT-10.0.2.15:47000,hostfwd=udp:127.0.0.1:$RPORT-10.0.2.15:49152 \
  -kernel "$ELF" >"$DIR/qemu.log" 2>&1 &
QPID=$!
for _ in $(seq 50); do grep -q "listening" "$DIR/qemu.log" && break; sleep 0.1; done
grep -q "listening" "$DIR/qemu.log" || fail "image did not start"

start_bridge() {  # start_bridge LOG [options]: sets BPID and BRIDGE (the bridge's port)
  local log=$1; shift
  "$BELTFORCE" can-bridge --listen 127.0.0.1:0 --peer 127.0.0.1:$PORT "$@" >"$log" 2>&1 &
  BPID=$!
  for _ in $(seq 50); do grep -q "listening on" "$log" && break; sleep 0.1; done
  BRIDGE=$(sed -n 's/^can-bridge: listening on 127.0.0.1:\([0-9]*\)$/\1/p' "$log")
  [ -n "$BRIDGE" ] || fail "bridge did not start: $(cat "$log")"
}
stop_bridge() { kill "$BPID"; wait "$BPID" 2>/dev/null || true; BPID=; }

# 1. garbage to the board: not the version byte; a bad DLC (9); a 4-byte runt
printf 'hello, board' >/dev/udp/127.0.0.1/$PORT
printf '\x01\x00\x00\x00\x01\x00\x00\x01\x23\x09\x00\x00\x00\x00\x00\x00\x00\x00' >/dev/udp/127.0.0.1/$PORT
printf '\x01\x00\x00\x00' >/dev/udp/127.0.0.1/$PORT

# 2. round trips through the bridge
start_bridge "$DIR/bridge1.log"
sleep 0.3  # the bridge's first keep-alive teaches the board its peer
printf 'garbage for the bridge' >/dev/udp/127.0.0.1/$BRIDGE
"$BELTFORCE" can-ping --can udp:127.0.0.1:$BRIDGE --count 200 --timeout-ms 500 --board-stats | tee "$DIR/ping1.log" ||
  fail "round trips"
grep -q "board: malformed 3 lost 0 " "$DIR/ping1.log" || fail "board counters after garbage: $(grep board: "$DIR/ping1.log")"
stop_bridge
grep -q "malformed 1," "$DIR/bridge1.log" || fail "bridge did not count its garbage: $(cat "$DIR/bridge1.log")"
cat "$DIR/bridge1.log"

# 3. a lossy link towards the board (800 ms per request: a TCG stall must not pass for a loss)
start_bridge "$DIR/bridge2.log" --lose-every 10
sleep 0.3
"$BELTFORCE" can-ping --can udp:127.0.0.1:$BRIDGE --count 100 --timeout-ms 800 --min-answers 90 --board-stats |
  tee "$DIR/ping2.log" || fail "lossy round trips"
grep -q "answered 90 lost 10" "$DIR/ping2.log" || fail "expected exactly the 10 injected losses"
grep -q "board: malformed 3 lost 10 " "$DIR/ping2.log" || fail "board's loss count: $(grep board: "$DIR/ping2.log")"
stop_bridge
cat "$DIR/bridge2.log"

# 4. CAN and RSI together
start_bridge "$DIR/bridge3.log"
sleep 0.3
"$BELTFORCE" sim robot --sensor 127.0.0.1:$RPORT --cycles 300 --cycle-ms 12 --timeout 100 --no-rt >"$DIR/robot.log" 2>&1 &
RBPID=$!
"$BELTFORCE" can-ping --can udp:127.0.0.1:$BRIDGE --count 300 --interval-ms 10 --timeout-ms 500 --board-stats |
  tee "$DIR/ping3.log" ||
  fail "round trips during RSI"
for _ in $(seq 200); do kill -0 "$RBPID" 2>/dev/null || break; sleep 0.1; done  # <= 20 s
kill "$RBPID" 2>/dev/null || true
wait "$RBPID" 2>/dev/null || true
stop_bridge
cat "$DIR/robot.log"
ok=$(sed -n 's/^cycles \([0-9]*\)  replies ok \([0-9]*\)  late (Delay) \([0-9]*\).*/\2 \3/p' "$DIR/robot.log")
[ -n "$ok" ] || fail "no RSI summary from the robot emulator"
read -r rsi_ok rsi_late <<<"$ok"
[ $((rsi_ok + rsi_late)) -ge 299 ] || fail "RSI packets unanswered while CAN ran: ok $rsi_ok late $rsi_late of 300"
grep -q "rsi accepted [1-9][0-9][0-9] " "$DIR/qemu.log" || fail "the board had not answered 100 RSI packets by the end of the CAN run"
echo "--- can_echo (QEMU) says:"; cat "$DIR/qemu.log"
echo "run-can-tunnel: PASS"
