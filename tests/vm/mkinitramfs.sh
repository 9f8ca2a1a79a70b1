#!/bin/bash
# usage: mkinitramfs.sh KERNEL_MODULE_DIR OUT.cpio.gz
# A tiny initramfs: busybox-static, the CAN + 9p + virtio modules of that kernel, tests/vm/init.sh.
# Everything else (test binaries, ctest, can-utils, iproute2) comes from the host root over 9p.
set -euo pipefail
MODDIR=$1 OUT=$2 HERE=$(cd "$(dirname "$0")" && pwd)
R=$(mktemp -d "$(dirname "$OUT")/rootfs.XXXX"); trap 'rm -rf "$R"' EXIT
mkdir -p "$R"/{bin,sbin,lib/modules,usr/bin,proc,sys,dev,tmp,mnt}
cp /bin/busybox "$R/bin/busybox"
file -L /bin/busybox | grep -q 'statically linked' || { echo "mkinitramfs: /bin/busybox is not static (install busybox-static)" >&2; exit 1; }
cp "$HERE/init.sh" "$R/init"; chmod 755 "$R/init"
kos=$("$HERE/moddeps.sh" "$MODDIR" can can-raw can-dev vcan 9p 9pnet_virtio virtio_pci virtio_mmio)
for ko in $kos; do   # newer kernels ship .ko.xz/.ko.zst, which busybox insmod cannot load
  n=$(basename "$ko"); n=${n%.xz}; n=${n%.zst}
  case $ko in *.xz) xz -dc "$ko";; *.zst) zstd -qdc "$ko";; *) cat "$ko";; esac > "$R/lib/modules/$n"
  echo "$n" >> "$R/lib/modules/load.order"
done
grep -q '^vcan.ko$' "$R/lib/modules/load.order" || { echo "mkinitramfs: vcan.ko not found" >&2; exit 1; }
(cd "$R" && find . | LC_ALL=C sort | cpio -o -H newc -R 0:0 --quiet | gzip -9) > "$OUT"
