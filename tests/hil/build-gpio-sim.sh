#!/bin/bash
# build-gpio-sim.sh: builds gpio-sim.ko (the kernel's configfs GPIO simulator) out of tree for a
# Debian kernel that ships without it (Debian 12's 6.1 has CONFIG_GPIO_SIM and CONFIG_IRQ_SIM off).
# gpio-sim.c, gpiolib.h and irq_sim.c come from the linux-source package matching the kernel and
# are linked into one module against linux-headers-<version>, with one patch: irq_sim.c calls
# handle_simple_irq(irq_to_desc(n)), but irq_to_desc is not exported to modules; it becomes
# generic_handle_irq(n), which does the same for a simple-IRQ descriptor.
#
# usage: build-gpio-sim.sh OUTDIR [KERNEL_VERSION]
#   KERNEL_VERSION defaults to the newest with /boot/vmlinuz-V and /lib/modules/V (run-guest.sh's rule).
#   Result: OUTDIR/<version>/gpio-sim.ko, reused while it is newer than the source tarball, and
#   OUTDIR/gpio-sim.ko, a link to the one for this version.
# Exit: 0 built or cached; 77 (skip) when linux-source or linux-headers is missing; 1 build error.
# Host setup: toolchain/install-deps.sh --hil (linux-source-6.1, linux-headers-amd64).
set -euo pipefail
SKIP=77
out=${1:?usage: build-gpio-sim.sh OUTDIR [KERNEL_VERSION]}
kv=${2:-}
if [ -z "$kv" ]; then
  for d in $(ls /lib/modules 2>/dev/null | sort -rV); do
    [ -e "/boot/vmlinuz-$d" ] && { kv=$d; break; }
  done
fi
skip() { echo "HIL SKIP: $*"; exit $SKIP; }
[ -n "$kv" ] || skip "no kernel image with modules (/boot/vmlinuz-*, /lib/modules/*)"
kdir=/lib/modules/$kv/build
[ -e "$kdir/Makefile" ] || skip "gpio-sim: no kernel headers for $kv ($kdir; apt-get install linux-headers-$kv)"
series=$(echo "$kv" | cut -d. -f1,2)  # 6.1.0-58-amd64 -> 6.1
tarball=/usr/src/linux-source-$series.tar.xz
[ -r "$tarball" ] || skip "gpio-sim: no kernel source $tarball (apt-get install linux-source-$series)"

dst=$out/$kv
ko=$dst/gpio-sim.ko
if [ -f "$ko" ] && [ "$ko" -nt "$tarball" ]; then
  ln -sfn "$kv/gpio-sim.ko" "$out/gpio-sim.ko"
  echo "gpio-sim: cached $ko"
  exit 0
fi
# The sources should be the image's own version; a different 6.1.x usually builds and works
# (vermagic comes from the headers), so only warn.
img=$(dpkg-query -W -f='${Version}' "linux-image-$kv" 2>/dev/null || true)
src=$(dpkg-query -W -f='${Version}' "linux-source-$series" 2>/dev/null || true)
[ -z "$img" ] || [ "$img" = "$src" ] ||
  echo "gpio-sim: warning: linux-source-$series is $src, linux-image-$kv is $img"

rm -rf "$dst"
mkdir -p "$dst"
tar -xJf "$tarball" -C "$dst" --strip-components=3 --wildcards \
  '*/drivers/gpio/gpio-sim.c' '*/drivers/gpio/gpiolib.h' '*/kernel/irq/irq_sim.c'
mv "$dst/gpio-sim.c" "$dst/gpio-sim-main.c"
sed -i 's/handle_simple_irq(irq_to_desc(irqnum));/generic_handle_irq(irqnum);/' "$dst/irq_sim.c"
grep -q 'generic_handle_irq(irqnum);' "$dst/irq_sim.c" ||
  { echo "gpio-sim: the irq_to_desc patch no longer applies to $tarball's irq_sim.c" >&2; exit 1; }
cat > "$dst/Makefile" <<'MK'
obj-m += gpio-sim.o
gpio-sim-objs := gpio-sim-main.o irq_sim.o
MK
if ! make -s -C "$kdir" M="$dst" modules > "$dst/build.log" 2>&1; then
  cat "$dst/build.log" >&2
  echo "gpio-sim: module build failed (log: $dst/build.log)" >&2
  exit 1
fi
ln -sfn "$kv/gpio-sim.ko" "$out/gpio-sim.ko"
echo "gpio-sim: built $ko"
