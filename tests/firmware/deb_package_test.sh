#!/bin/sh
# deb_package_test.sh BUILD_DIR SOURCE_DIR WORKDIR ARCH: cpack builds the .deb; dpkg-deb lists the
# files and fields the board needs; the package unpacked into a scratch root (dpkg -x) has a working
# binary, its default config is a conffile that --check-config judges (refused without the Kalibr
# files, accepted with them), and its unit verifies. Exit 77 (skip) without cpack/dpkg-deb.
set -u
build=$1 src=$2 work=$3 arch=$4
for tool in cpack dpkg-deb; do
  command -v $tool >/dev/null 2>&1 || { echo "SKIP: $tool not installed"; exit 77; }
done
rm -rf "$work" && mkdir -p "$work" || exit 1
fail=0
check() { # check DESCRIPTION COMMAND...
  what=$1; shift
  if "$@"; then echo "ok: $what"; else echo "FAIL: $what"; fail=1; fi
}
cpack -G DEB --config "$build/CPackConfig.cmake" -B "$work" > "$work/cpack.txt" 2>&1 || { cat "$work/cpack.txt"; exit 1; }
deb=$(ls "$work"/vio-firmware_*_"$arch".deb 2>/dev/null | head -n 1)
[ -n "$deb" ] || { echo "FAIL: no vio-firmware_*_$arch.deb in $work"; ls "$work"; exit 1; }
echo "package: $(basename "$deb") ($(wc -c < "$deb") bytes)"

dpkg-deb -I "$deb" > "$work/info.txt" || exit 1
dpkg-deb -c "$deb" > "$work/contents.txt" || exit 1
cat "$work/info.txt"
field() { sed -n "s/^ $1: //p" "$work/info.txt"; }
check "Package vio-firmware" [ "$(field Package)" = vio-firmware ]
check "Architecture $arch" [ "$(field Architecture)" = "$arch" ]
check "Version from the project" [ -n "$(field Version)" ]
depends=$(field Depends)
for lib in libc6 libstdc++6 libyaml-cpp; do
  check "Depends names $lib (dpkg-shlibdeps)" sh -c "echo '$depends' | grep -q '$lib'"
done
check "Maintainer set" [ -n "$(field Maintainer)" ]
check "Description set" [ -n "$(field Description)" ]
for f in ./usr/bin/vio-firmware ./usr/bin/vio-can-decode-candump ./usr/bin/vio-can-monitor \
         ./lib/systemd/system/vio-firmware.service ./etc/vio-firmware/config.yaml \
         ./usr/share/doc/vio-firmware/examples/raspberry-pi-5.yaml ./usr/share/doc/vio-firmware/examples/jetson-orin-nano.yaml \
         ./usr/share/doc/vio-firmware/examples/replay-euroc.yaml ./usr/share/doc/vio-firmware/config.md \
         ./usr/share/doc/vio-firmware/copyright ./usr/share/vio-firmware/vio.dbc ./usr/share/vio-firmware/vio_can.h \
         ./usr/share/vio-firmware/vio-can-monitor; do
  check "contains $f" grep -q " $f\$" "$work/contents.txt"
done
check "binaries are executable" sh -c "grep ' ./usr/bin/vio-firmware\$' '$work/contents.txt' | grep -q '^-rwxr-xr-x'"
mkdir -p "$work/control" && dpkg-deb -e "$deb" "$work/control" || exit 1
check "config.yaml is a conffile" grep -qx /etc/vio-firmware/config.yaml "$work/control/conffiles"
for s in postinst prerm postrm; do check "$s present and executable" [ -x "$work/control/$s" ]; done

root=$work/root
dpkg -x "$deb" "$root" || exit 1
check "default config equals the Raspberry Pi 5 example" cmp -s "$root/etc/vio-firmware/config.yaml" "$src/firmware/config/boards/raspberry-pi-5.yaml"
check "monitor wrapper points at the installed DBC" grep -q /usr/share/vio-firmware/vio.dbc "$root/usr/bin/vio-can-monitor"
if [ "$arch" = "$(dpkg --print-architecture)" ]; then
  bin=$root/usr/bin/vio-firmware
  check "packaged binary runs (--help)" sh -c "'$bin' --help > '$work/help.txt'"
  # Without the board's Kalibr files the default config is refused (exit 6), naming the key.
  "$bin" --check-config "$root/etc/vio-firmware/config.yaml" > /dev/null 2> "$work/check1.txt"; rc=$?
  cat "$work/check1.txt"
  check "default config without calibration: exit 6" [ "$rc" -eq 6 ]
  check "... naming calibration.camchain" grep -q "'calibration.camchain'" "$work/check1.txt"
  cp "$src/tests/firmware/data/kalibr_euroc_camchain-imucam.yaml" "$root/etc/vio-firmware/camchain-imucam.yaml"
  cp "$src/tests/firmware/data/kalibr_imu_flat.yaml" "$root/etc/vio-firmware/imu.yaml"
  check "default config with calibration: exit 0" sh -c "'$bin' --check-config '$root/etc/vio-firmware/config.yaml' > '$work/check2.txt'"
  for ex in raspberry-pi-5 jetson-orin-nano replay-euroc; do
    cp "$root/usr/share/doc/vio-firmware/examples/$ex.yaml" "$root/etc/vio-firmware/$ex.yaml"
    check "example $ex passes --check-config" sh -c "'$bin' --check-config '$root/etc/vio-firmware/$ex.yaml' > /dev/null"
  done
  if command -v systemd-analyze >/dev/null 2>&1; then
    sed "s#/usr/bin/vio-firmware#$bin#g" "$root/lib/systemd/system/vio-firmware.service" > "$work/vio-firmware.service"
    check "packaged unit verifies" sh -c "out=\$(systemd-analyze verify '$work/vio-firmware.service' 2>&1) && [ -z \"\$out\" ]"
  fi
fi
[ "$fail" -eq 0 ] && echo "package ok"
exit $fail
