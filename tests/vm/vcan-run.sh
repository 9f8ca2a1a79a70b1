#!/bin/bash
# usage: tests/vm/vcan-run.sh [--] CMD [ARGS...]
# Runs a host command (dynamically linked host-built binaries are fine) inside a throw-away qemu
# TCG VM that has real SocketCAN interfaces vcan0 and vcan1, and exits with the command's status.
# Guest: Debian kernel + tiny initramfs (tests/vm/setup.sh); the host's / is shared read-only over
# 9p and chrooted into; $PWD is shared read-write at the same path; /tmp and /run are fresh tmpfs.
# A panic, hang, missing module or set-up failure is a failure (exit 2, 124 or 90..99), never 0.
# When a run fails or times out, the guest console (the command's output and the kernel's
# messages: warnings and above, RT throttling and hung tasks included) and the guest's dmesg are
# kept in VCANVM_LOGDIR (default build/vm-logs) and the path is printed; a passing run keeps none.
# env: VCANVM_FLAVOUR (amd64 | rt-amd64), VCANVM_KERNEL, VCANVM_INITRD, VCANVM_MEM (512 MB),
#      VCANVM_TIMEOUT (300 s), VCANVM_APPEND (extra kernel args), VCANVM_QEMU_EXTRA, VCANVM_LOG (console copy),
#      VCANVM_LOGDIR
set -u
HERE=$(cd "$(dirname "$0")" && pwd)
CUR=$HERE/cache/current-${VCANVM_FLAVOUR:-amd64}
KERNEL=${VCANVM_KERNEL:-$CUR/vmlinux}
INITRD=${VCANVM_INITRD:-$CUR/initrd.cpio.gz}
[ "${1:-}" = -- ] && shift
[ $# -ge 1 ] || { echo "usage: $0 [--] CMD [ARGS...]" >&2; exit 2; }
[ -s "$KERNEL" ] && [ -s "$INITRD" ] || { echo "vcan-run: no VM image at $CUR (run tests/vm/setup.sh ${VCANVM_FLAVOUR:-amd64})" >&2; exit 2; }
# < 96 MB hangs silently; below ~256 MB the 9p page cache makes ctest slow
MEM=${VCANVM_MEM:-512}
CTL=$(mktemp -d "$HERE/cache/ctl.XXXXXX"); trap 'rm -rf "$CTL"' EXIT
printf '%s\n' "$PWD" > "$CTL/workdir"
{ printf 'cd %q || exit 96\n' "$PWD"; printf 'exec'; printf ' %q' "$@"; printf '\n'; } > "$CTL/cmd.sh"
LOGDIR=${VCANVM_LOGDIR:-$PWD/build/vm-logs}
mkdir -p "$LOGDIR"
STAMP=vcan-${VCANVM_FLAVOUR:-amd64}-$(date +%Y%m%d-%H%M%S)-$$
CONSOLE=$LOGDIR/$STAMP.console.log
LOG=${VCANVM_LOG:-/dev/null}
# keep the console and the guest's dmesg only when the run failed (exit status in $1)
keep_logs() {
  if [ "$1" -eq 0 ]; then rm -f "$CONSOLE"; return; fi
  [ -s "$CTL/dmesg.txt" ] && cp "$CTL/dmesg.txt" "$LOGDIR/$STAMP.dmesg.txt"
  echo "vcan-run: guest console kept in $CONSOLE$([ -s "$LOGDIR/$STAMP.dmesg.txt" ] && echo ", guest dmesg in $LOGDIR/$STAMP.dmesg.txt")" >&2
}
# Line by line to the console file (sed -u; tr would hold the output of a hung guest in its buffer).
# The pc machine, not microvm (microvm hung about 1 boot in 10). multidevs=remap: / spans devices.
timeout -k 5 "${VCANVM_TIMEOUT:-300}" qemu-system-x86_64 -M pc -accel tcg -m "$MEM" -nographic -no-reboot -nic none \
  -kernel "$KERNEL" -initrd "$INITRD" \
  -append "console=ttyS0 quiet panic=-1 ${VCANVM_APPEND:-}" \
  -device isa-debug-exit,iobase=0xf4,iosize=0x04 \
  -virtfs "local,path=/,mount_tag=hostroot,security_model=none,multidevs=remap,readonly=on" \
  -virtfs "local,path=$CTL,mount_tag=ctl,security_model=none,multidevs=remap" \
  -virtfs "local,path=$PWD,mount_tag=work,security_model=none,multidevs=remap" \
  ${VCANVM_QEMU_EXTRA:-} < /dev/null 2>&1 | sed -u -e 's/\r//g' -e 's/^.*Booting from ROM\.*//' -e '/SeaBIOS/d' -e '/^\s*$/d' |
  tee -a "$LOG" "$CONSOLE"
qrc=${PIPESTATUS[0]}
case $qrc in 124|137) echo "vcan-run: VM TIMEOUT after ${VCANVM_TIMEOUT:-300} s (hang?)" >&2; keep_logs 124; exit 124;; esac
# qemu exits 2*rc+1 through isa-debug-exit; 0 means the guest powered off without reporting (panic)
if (( qrc % 2 == 1 )); then
  grc=$(( (qrc - 1) / 2 ))
  if [ -s "$CTL/rc" ]; then rc=$(cat "$CTL/rc"); keep_logs "$rc"; exit "$rc"; fi
  echo "vcan-run: guest set-up failed, rc=$grc" >&2; keep_logs 2; exit $(( grc == 0 ? 2 : grc ))
fi
echo "vcan-run: guest did not report (panic/poweroff?), qemu rc=$qrc" >&2; keep_logs 2; exit 2
