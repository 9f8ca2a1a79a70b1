#!/bin/bash
# usage: tests/vm/setup.sh [amd64|rt-amd64]     (default amd64)
# Idempotent set-up of the vcan test VM for one kernel flavour, cached under tests/vm/cache/:
#   1. resolve the ABI-versioned Debian kernel package (linux-image-6.1.0-NN-<flavour>) through the
#      metapackage, `apt-get download` it (nothing is installed into /boot),
#   2. unpack only vmlinuz, its config and the CAN/9p/virtio modules,
#   3. extract the ELF vmlinux (direct PVH boot), build the initramfs.
# Result: tests/vm/cache/current-<flavour>/{vmlinux,initrd.cpio.gz,release}.
# Host packages (qemu-system-x86, busybox-static, can-utils, cpio, xz-utils) come from scripts/setup.sh.
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
CACHE=$HERE/cache
FLAVOUR=${1:-amd64}
case $FLAVOUR in amd64|rt-amd64) ;; *) echo "usage: $0 [amd64|rt-amd64]" >&2; exit 2;; esac
for t in qemu-system-x86_64 busybox cpio xz objcopy dpkg-deb apt-get file gzip; do
  command -v $t >/dev/null || { echo "vm setup: '$t' missing (run scripts/setup.sh)" >&2; exit 1; }
done
mkdir -p "$CACHE"
exec 9>"$CACHE/.setup.lock"; flock 9   # concurrent runs (several engineers, CI jobs) share the cache
resolve() { apt-cache depends "linux-image-$FLAVOUR" 2>/dev/null | awk '/Depends: linux-image-[0-9]/{print $2; exit}'; }
PKG=$(resolve)
if [ -z "$PKG" ]; then   # stale or missing package lists: refresh once (old ABIs leave the archive)
  apt-get update -qq || true
  PKG=$(resolve)
fi
if [ -z "$PKG" ]; then   # offline: fall back to what is cached
  if [ -s "$CACHE/current-$FLAVOUR/vmlinux" ]; then echo "vm setup: apt unavailable, using cached $(readlink "$CACHE/current-$FLAVOUR")"; exit 0; fi
  echo "vm setup: cannot resolve linux-image-$FLAVOUR (apt-cache) and nothing cached" >&2; exit 1
fi
KVER=${PKG#linux-image-}; K=$CACHE/kernel-$KVER
if [ ! -s "$K/vmlinux" ]; then
  rm -rf "$K"; mkdir -p "$K/deb"
  (cd "$K/deb" && apt-get download -q "$PKG" 2>&1 | grep -v 'unsandboxed' || true)
  ls "$K"/deb/*.deb >/dev/null 2>&1 || { echo "vm setup: apt-get download $PKG failed" >&2; exit 1; }
  M=./lib/modules/$KVER
  dpkg-deb --fsys-tarfile "$K"/deb/*.deb | tar -x -C "$K" --wildcards "./boot/vmlinuz-$KVER" "./boot/config-$KVER" \
    "$M/modules.builtin" "$M/kernel/net/can/*" "$M/kernel/drivers/net/can/*" "$M/kernel/net/9p/*" \
    "$M/kernel/fs/9p/*" "$M/kernel/fs/netfs/*" "$M/kernel/fs/fscache/*" "$M/kernel/drivers/virtio/*"
  rm -rf "$K/deb"
  "$HERE/extract-vmlinux.sh" "$K/boot/vmlinuz-$KVER" "$K/vmlinux.tmp.$$"
  mv "$K/vmlinux.tmp.$$" "$K/vmlinux"
fi
if [ ! -s "$K/initrd.cpio.gz" ] || [ "$HERE/init.sh" -nt "$K/initrd.cpio.gz" ] || [ "$HERE/mkinitramfs.sh" -nt "$K/initrd.cpio.gz" ]; then
  "$HERE/mkinitramfs.sh" "$K/lib/modules/$KVER" "$K/initrd.cpio.gz.tmp.$$"
  mv "$K/initrd.cpio.gz.tmp.$$" "$K/initrd.cpio.gz"   # atomic: a running VM keeps its open file
fi
echo "$KVER" > "$K/release"
ln -sfn "kernel-$KVER" "$CACHE/current-$FLAVOUR"
echo "vm setup: ready $CACHE/current-$FLAVOUR -> kernel-$KVER"
