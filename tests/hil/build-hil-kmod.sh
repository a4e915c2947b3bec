#!/bin/bash
# build-hil-kmod.sh: builds one of the project's out-of-tree test modules (tests/hil/kmod/NAME.c:
# spi-icm42688-sim, spi-adis16448-sim) against linux-headers-<version>, for the qemu guest of
# run-guest.sh (--ko).
#
# usage: build-hil-kmod.sh NAME OUTDIR [KERNEL_VERSION]
#   KERNEL_VERSION defaults to the newest with /boot/vmlinuz-V and /lib/modules/V (run-guest.sh's rule).
#   Result: OUTDIR/<version>/NAME.ko, reused while newer than the source, kmod/Makefile and this
#   script, and OUTDIR/NAME.ko, a link to the one for this version.
# Exit: 0 built or cached; 77 (skip) when the kernel headers are missing; 1 build error (a warning
# in the module build is an error).
# Host setup: toolchain/install-deps.sh --hil (linux-headers-amd64).
set -euo pipefail
SKIP=77
name=${1:?usage: build-hil-kmod.sh NAME OUTDIR [KERNEL_VERSION]}
out=${2:?usage: build-hil-kmod.sh NAME OUTDIR [KERNEL_VERSION]}
kv=${3:-}
here=$(cd "$(dirname "$0")" && pwd)
src=$here/kmod/$name.c
[ -f "$src" ] || { echo "build-hil-kmod.sh: no module source $src" >&2; exit 1; }
if [ -z "$kv" ]; then
  for d in $(ls /lib/modules 2>/dev/null | sort -rV); do
    [ -e "/boot/vmlinuz-$d" ] && { kv=$d; break; }
  done
fi
skip() { echo "HIL SKIP: $*"; exit $SKIP; }
[ -n "$kv" ] || skip "no kernel image with modules (/boot/vmlinuz-*, /lib/modules/*)"
kdir=/lib/modules/$kv/build
[ -e "$kdir/Makefile" ] || skip "$name: no kernel headers for $kv ($kdir; apt-get install linux-headers-$kv)"
command -v make >/dev/null || skip "$name: make not installed"

mkdir -p "$out"
out=$(cd "$out" && pwd)  # kbuild needs M= absolute
dst=$out/$kv
ko=$dst/$name.ko
fresh=1
for dep in "$src" "$here/kmod/Makefile" "$0" "$here"/kmod/*.h; do
  [ -f "$ko" ] && [ "$ko" -nt "$dep" ] || fresh=0
done
if [ "$fresh" = 1 ]; then
  ln -sfn "$kv/$name.ko" "$out/$name.ko"
  echo "$name: cached $ko"
  exit 0
fi
rm -rf "$dst"
mkdir -p "$dst"
cp "$src" "$here"/kmod/*.h "$dst/"
# Only this module: kmod/Makefile lists them all, the copy builds one.
echo "obj-m += $name.o" > "$dst/Kbuild"
if ! make -s -C "$kdir" M="$dst" modules > "$dst/build.log" 2>&1; then
  cat "$dst/build.log" >&2
  echo "$name: module build failed (log: $dst/build.log)" >&2
  exit 1
fi
# Warnings are errors here too: the log must be clean apart from kbuild's own notes.
if grep -q 'warning:' "$dst/build.log"; then
  cat "$dst/build.log" >&2
  echo "$name: the module build warned (log: $dst/build.log)" >&2
  exit 1
fi
ln -sfn "$kv/$name.ko" "$out/$name.ko"
echo "$name: built $ko"
