#!/bin/bash
# run-guest.sh: hardware-in-loop tests against real kernel drivers on a host whose own kernel lacks
# them. Boots Debian's own kernel (package linux-image-amd64) under qemu-system-x86_64 with software
# emulation (TCG, no KVM needed) from a small initramfs built here: busybox, the test binaries and
# every shared library ldd names, the kernel modules in dependency order, can-utils and iproute2
# (plus any --tool, e.g. v4l2-ctl).
# The guest brings up vcan0 (classic and FD, MTU 72), runs each test binary, prints
# "HIL RESULT <name> PASS|FAIL" per binary on the serial console, then powers off.
#
# usage: run-guest.sh [options] NAME=BINARY[:GTEST_FILTER] ...
#   --work DIR         where the initramfs, the guest script and boot.log go (default: a temp dir)
#   --timeout S        whole guest run, boot included (default 300)
#   --kernel-version V /lib/modules/V and /boot/vmlinuz-V (default: newest with both present)
#   --module 'M [P=V ...]'  one more kernel module for the guest, with its parameters, e.g.
#                      --module 'vivid node_types=0x101' (repeatable; can-raw vcan sch_tbf always)
#   --tool T           one more host program for the guest's /usr/bin, with its libraries, e.g.
#                      v4l2-ctl (repeatable; exit 77 when absent on the host)
#   --ko FILE          an out-of-tree module file (e.g. gpio-sim.ko from build-gpio-sim.sh),
#                      insmodded after the --module ones (repeatable)
# Exit: 0 every binary passed; 1 a failure, a missing result or a timeout; 77 (CTest
# SKIP_RETURN_CODE) when qemu, the kernel image or busybox is absent. One-time host setup:
#   toolchain/install-deps.sh --hil
set -euo pipefail

SKIP=77
work="" timeout_s=300 kv="" modules=(can-raw vcan sch_tbf) tools=(ip candump cansend canplayer cangen tc) tests=()
kos=()
while [ $# -gt 0 ]; do
  case $1 in
    --work) work=$2; shift 2 ;;
    --timeout) timeout_s=$2; shift 2 ;;
    --kernel-version) kv=$2; shift 2 ;;
    --module) modules+=("$2"); shift 2 ;;
    --tool) tools+=("$2"); shift 2 ;;
    --ko) kos+=("$2"); shift 2 ;;
    -h|--help) sed -n '2,23p' "$0"; exit 0 ;;
    -*) echo "run-guest.sh: unknown option '$1'" >&2; exit 2 ;;
    *) tests+=("$1"); shift ;;
  esac
done
[ ${#tests[@]} -gt 0 ] || { echo "run-guest.sh: no test given (expected NAME=BINARY[:FILTER])" >&2; exit 2; }

skip() { echo "HIL SKIP: $*"; exit $SKIP; }
command -v qemu-system-x86_64 >/dev/null || skip "qemu-system-x86_64 not installed (toolchain/install-deps.sh --hil)"
BUSYBOX=/bin/busybox
[ -x "$BUSYBOX" ] || BUSYBOX=$(command -v busybox || true)
[ -n "$BUSYBOX" ] && ! ldd "$BUSYBOX" >/dev/null 2>&1 ||
  skip "busybox-static not installed (a statically linked busybox is the guest's userland)"
if [ -z "$kv" ]; then
  for d in $(ls /lib/modules 2>/dev/null | sort -rV); do
    [ -e "/boot/vmlinuz-$d" ] && { kv=$d; break; }
  done
fi
[ -n "$kv" ] || skip "no kernel image with modules (/boot/vmlinuz-* and /lib/modules/*; apt-get install linux-image-amd64)"
KERNEL=/boot/vmlinuz-$kv
[ -r "$KERNEL" ] || skip "$KERNEL is not readable by $(id -un) (Debian installs it mode 0600; run as root or chmod it)"
for t in "${tools[@]}" modprobe cpio; do
  command -v "$t" >/dev/null || skip "'$t' not installed (toolchain/install-deps.sh --hil)"
done

[ -n "$work" ] || work=$(mktemp -d /tmp/vio-hil.XXXXXX)
mkdir -p "$work"
work=$(cd "$work" && pwd)
root=$work/root
rm -rf "$root"
mkdir -p "$root"/{bin,sbin,dev,proc,sys,tmp,etc,usr/bin,lib/modules}

# Busybox applets as symlinks (its --list names busybox itself: keep the binary).
cp "$BUSYBOX" "$root/bin/busybox"
for a in $("$BUSYBOX" --list); do
  [ "$a" = busybox ] || ln -sf busybox "$root/bin/$a"
done

# A host binary and its shared libraries (same paths as on the host; the guest has the host's
# glibc, so host-built tests run unchanged).
add_binary() {
  local src=$1 dst=$2
  install -D -m755 "$src" "$root$dst"
  ldd "$src" 2>/dev/null | grep -o '/[^ ]*' | while read -r lib; do
    [ -e "$root$lib" ] || install -D -m755 "$lib" "$root$lib"
  done
}
for t in "${tools[@]}"; do add_binary "$(command -v "$t")" "/usr/bin/${t##*/}"; done

# Test binaries: /hil/<name>, with the gtest filter, if any, in the guest script.
guest_tests=""
for spec in "${tests[@]}"; do
  name=${spec%%=*} rest=${spec#*=}
  bin=${rest%%:*} filter=""
  [ "$rest" != "$bin" ] && filter=${rest#*:}
  [ -x "$bin" ] || { echo "run-guest.sh: test binary '$bin' (for $name) not found or not executable" >&2; exit 1; }
  add_binary "$bin" "/hil/$name"
  guest_tests+="run_test $name '${filter:-*}'"$'\n'
done

# Kernel modules in dependency order (modprobe --show-depends prints the insmod lines, the module
# itself last: its parameters go on that line). /etc/modules.load: "path [param=value ...]".
: > "$root/etc/modules.load"
for spec in "${modules[@]}"; do
  read -r m params <<< "$spec"
  deps=$(modprobe -S "$kv" --show-depends "$m") || { echo "run-guest.sh: no module '$m' for kernel $kv" >&2; exit 1; }
  printf '%s\n' "$deps" | awk -v p="$params" '$1 == "insmod" {l[++n] = $2} END {for (i = 1; i <= n; i++) print l[i] (i == n && p != "" ? " " p : "")}'
done | awk '!seen[$1]++' | while read -r f params; do
  install -D -m644 "$f" "$root$f"
  echo "$f${params:+ $params}" >> "$root/etc/modules.load"
done
for f in "${kos[@]}"; do
  [ -r "$f" ] || { echo "run-guest.sh: module file '$f' not found" >&2; exit 1; }
  install -D -m644 "$f" "$root/lib/modules/extra/${f##*/}"
  echo "/lib/modules/extra/${f##*/}" >> "$root/etc/modules.load"
done

cat > "$root/init" <<GUEST
#!/bin/sh
export PATH=/usr/bin:/bin HOME=/tmp
mount -t proc proc /proc; mount -t sysfs sys /sys; mount -t devtmpfs dev /dev; mount -t tmpfs tmp /tmp
cd /tmp
while read -r m a; do insmod "\$m" \$a || echo "HIL INSMOD FAIL \$m \$a"; done < /etc/modules.load
# iproute2 by full path: busybox sh runs its own (smaller) ip/tc applets before searching PATH.
/usr/bin/ip link set lo up
/usr/bin/ip link add dev vcan0 type vcan && /usr/bin/ip link set vcan0 mtu 72 &&
  /usr/bin/ip link set vcan0 up || echo "HIL VCAN FAIL"
echo "HIL BOOTED kernel \$(uname -r) cpus \$(nproc) uptime \$(cut -d' ' -f1 /proc/uptime)s"
run_test() {
  t0=\$(cut -d' ' -f1 /proc/uptime)
  /hil/\$1 --gtest_filter="\$2" --gtest_color=no 2>&1
  rc=\$?
  t1=\$(cut -d' ' -f1 /proc/uptime)
  if [ \$rc = 0 ]; then echo "HIL RESULT \$1 PASS (\$t0 s -> \$t1 s)"; else echo "HIL RESULT \$1 FAIL rc=\$rc"; fi
}
$guest_tests
echo "HIL DONE uptime \$(cut -d' ' -f1 /proc/uptime)s"
poweroff -f
GUEST
chmod +x "$root/init"
(cd "$root" && find . | cpio -o -H newc --quiet | gzip -1) > "$work/initramfs.cpio.gz"

echo "HIL booting $KERNEL ($(du -h "$work/initramfs.cpio.gz" | cut -f1) initramfs), log: $work/boot.log"
start=$(date +%s.%N)
set +e
timeout --kill-after=10 "$timeout_s" qemu-system-x86_64 -nographic -no-reboot -m 1024 -smp 2 \
  -cpu max -accel tcg,thread=multi -nic none -kernel "$KERNEL" -initrd "$work/initramfs.cpio.gz" \
  -append "console=ttyS0 panic=-1 quiet" < /dev/null > "$work/boot.log" 2>&1
qrc=$?
set -e
end=$(date +%s.%N)
tr -d '\r' < "$work/boot.log" | sed 's/\x1b\[[0-9;?]*[a-zA-Z]//g' | grep -v '^$' > "$work/console.log" || true
cat "$work/console.log"
elapsed=$(awk -v a="$start" -v b="$end" 'BEGIN {printf "%.1f", b - a}')

fail=0
[ $qrc = 124 ] || [ $qrc = 137 ] && { echo "HIL TIMEOUT after ${timeout_s}s"; fail=1; }
grep -q '^HIL DONE' "$work/console.log" || { echo "HIL: the guest did not finish (no 'HIL DONE')"; fail=1; }
grep -q 'HIL INSMOD FAIL\|HIL VCAN FAIL' "$work/console.log" && { echo "HIL: guest setup failed"; fail=1; }
passed=0
for spec in "${tests[@]}"; do
  name=${spec%%=*}
  if grep -q "^HIL RESULT $name PASS" "$work/console.log"; then
    passed=$((passed + 1))
  else
    echo "HIL: $name did not pass"; fail=1
  fi
done
echo "HIL SUMMARY $passed/${#tests[@]} binaries passed, launch to power-off ${elapsed}s, kernel $kv"
exit $fail
