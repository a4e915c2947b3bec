#!/bin/bash
# build-spi-icm42688-sim.sh: builds the project's emulated ICM-42688-P SPI module
# (tests/hil/kmod/spi-icm42688-sim.c: a virtual SPI controller with the chip behind spidev) out of
# tree against linux-headers-<version>, for the qemu guest of run-guest.sh (--ko).
#
# usage: build-spi-icm42688-sim.sh OUTDIR [KERNEL_VERSION]
#   KERNEL_VERSION defaults to the newest with /boot/vmlinuz-V and /lib/modules/V (run-guest.sh's rule).
#   Result: OUTDIR/<version>/spi-icm42688-sim.ko, reused while newer than the source and Makefile,
#   and OUTDIR/spi-icm42688-sim.ko, a link to the one for this version.
# Exit: 0 built or cached; 77 (skip) when the kernel headers are missing; 1 build error.
# Host setup: toolchain/install-deps.sh --hil (linux-headers-amd64).
set -euo pipefail
SKIP=77
out=${1:?usage: build-spi-icm42688-sim.sh OUTDIR [KERNEL_VERSION]}
kv=${2:-}
here=$(cd "$(dirname "$0")" && pwd)
src=$here/kmod/spi-icm42688-sim.c
if [ -z "$kv" ]; then
  for d in $(ls /lib/modules 2>/dev/null | sort -rV); do
    [ -e "/boot/vmlinuz-$d" ] && { kv=$d; break; }
  done
fi
skip() { echo "HIL SKIP: $*"; exit $SKIP; }
[ -n "$kv" ] || skip "no kernel image with modules (/boot/vmlinuz-*, /lib/modules/*)"
kdir=/lib/modules/$kv/build
[ -e "$kdir/Makefile" ] || skip "spi-icm42688-sim: no kernel headers for $kv ($kdir; apt-get install linux-headers-$kv)"
command -v make >/dev/null || skip "spi-icm42688-sim: make not installed"

dst=$out/$kv
ko=$dst/spi-icm42688-sim.ko
if [ -f "$ko" ] && [ "$ko" -nt "$src" ] && [ "$ko" -nt "$here/kmod/Makefile" ]; then
  ln -sfn "$kv/spi-icm42688-sim.ko" "$out/spi-icm42688-sim.ko"
  echo "spi-icm42688-sim: cached $ko"
  exit 0
fi
rm -rf "$dst"
mkdir -p "$dst"
cp "$src" "$here/kmod/Makefile" "$dst/"
if ! make -s -C "$kdir" M="$dst" modules > "$dst/build.log" 2>&1; then
  cat "$dst/build.log" >&2
  echo "spi-icm42688-sim: module build failed (log: $dst/build.log)" >&2
  exit 1
fi
# Warnings are errors here too: the log must be clean apart from kbuild's own notes.
if grep -q 'warning:' "$dst/build.log"; then
  cat "$dst/build.log" >&2
  echo "spi-icm42688-sim: the module build warned (log: $dst/build.log)" >&2
  exit 1
fi
ln -sfn "$kv/spi-icm42688-sim.ko" "$out/spi-icm42688-sim.ko"
echo "spi-icm42688-sim: built $ko"
