#!/bin/busybox sh
# /init (PID 1) of the vcan test initramfs. Loads the CAN/9p/virtio modules, creates vcan0 (and
# vcan1), mounts the host's / read-only and the work directory read-write over 9p, chroots into
# the host root and runs /run/ctl/cmd.sh (written by vcan-run.sh). The command's exit status goes
# back to the host twice: /ctl/rc (9p) and isa-debug-exit (qemu exits with 2*rc+1). Any set-up
# failure reports a distinct code 90..99; a panic or hang reports nothing, which vcan-run.sh treats
# as a failure.
/bin/busybox mkdir -p /proc /sys /dev /tmp /mnt /sbin /usr/bin /usr/sbin
/bin/busybox --install -s /bin
export PATH=/bin:/sbin:/usr/bin:/usr/sbin
mount -t proc proc /proc; mount -t sysfs sys /sys; mount -t devtmpfs dev /dev; mount -t tmpfs tmp /tmp

report() {  # $1 = exit code
  rc=$1; [ "$rc" -gt 127 ] && rc=127
  [ -d /ctl ] && echo "$1" > /ctl/rc 2>/dev/null
  echo "VCANVM_RC=$1 (guest uptime $(cut -d' ' -f1 /proc/uptime) s)"
  sync
  printf "\\$(printf %o "$rc")" | dd of=/dev/port bs=1 seek=244 count=1 2>/dev/null
  poweroff -f
}

for m in $(cat /lib/modules/load.order); do insmod /lib/modules/$m || { echo "insmod $m failed"; report 90; }; done
ip link set up lo || report 89   # UDP tests on 127.0.0.1 (RSI loopback)
for i in vcan0 vcan1; do
  ip link add dev $i type vcan || report 91
  ip link set up $i || report 92
done
echo "vcan0 vcan1 up at guest uptime $(cut -d' ' -f1 /proc/uptime) s"
# The kernel's warnings on the console from here on (RT throttling, hung tasks: the console is
# kept when a run fails), and hung tasks reported after 30 s instead of 120.
dmesg -n 5 2>/dev/null
[ -w /proc/sys/kernel/hung_task_timeout_secs ] && echo 30 > /proc/sys/kernel/hung_task_timeout_secs

O=trans=virtio,version=9p2000.L,msize=262144
mkdir -p /newroot /ctl
mount -t 9p -o $O,ro,cache=loose hostroot /newroot || report 93
mount -t 9p -o $O ctl /ctl || report 94
mount -t proc proc /newroot/proc; mount -t sysfs sys /newroot/sys; mount -o bind /dev /newroot/dev
mount -t tmpfs tmp /newroot/tmp; mount -t tmpfs run /newroot/run
mkdir -p /newroot/dev/shm /newroot/run/ctl; mount -t tmpfs shm /newroot/dev/shm; mount -o bind /ctl /newroot/run/ctl
WORK=$(cat /ctl/workdir)
# A work directory under /tmp or /run (CI clones land anywhere) lies inside the fresh tmpfs just
# mounted: make its mount point there; elsewhere it must exist in the host root.
case "$WORK" in /tmp/*|/run/*) mkdir -p "/newroot$WORK" ;; esac
[ -d "/newroot$WORK" ] && mount -t 9p -o $O work "/newroot$WORK" || report 95
echo "host root + $WORK mounted at guest uptime $(cut -d' ' -f1 /proc/uptime) s"
chroot /newroot /usr/bin/env -i HOME=/root TERM=dumb PATH=/usr/local/bin:/usr/bin:/bin:/usr/sbin:/sbin \
  /bin/bash /run/ctl/cmd.sh   # bash: vcan-run.sh quotes with printf %q
rc=$?
dmesg > /ctl/dmesg.txt 2>/dev/null   # beside the console when the run failed (vcan-run.sh)
sync; umount "/newroot$WORK"
report $rc
