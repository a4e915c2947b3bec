#!/bin/sh
# systemd_unit_test.sh UNIT VIO_FIRMWARE WORKDIR: `systemd-analyze verify` accepts the unit (no
# errors, no unknown keys), with its /usr/bin/vio-firmware pointed at the built binary (verify checks
# that ExecStart= is executable), and the unit has the settings the board relies on.
# Exit 77 (skip) without systemd-analyze.
set -u
unit=$1 bin=$2 work=$3
if ! command -v systemd-analyze >/dev/null 2>&1; then
  echo "SKIP: systemd-analyze not installed (apt-get install systemd)"; exit 77
fi
mkdir -p "$work" || exit 1
copy=$work/vio-firmware.service
sed "s#/usr/bin/vio-firmware#$bin#g" "$unit" > "$copy" || exit 1
out=$(systemd-analyze verify "$copy" 2>&1); rc=$?
echo "systemd-analyze verify: rc=$rc"
[ -n "$out" ] && echo "$out"
fail=0
[ "$rc" -eq 0 ] || fail=1
[ -z "$out" ] || { echo "FAIL: verify printed warnings (an unknown or misspelt key is only a warning)"; fail=1; }
for want in '^Type=notify$' '^NotifyAccess=main$' '^WatchdogSec=' '^Restart=on-failure$' '^LimitRTPRIO=99$' \
            '^LimitMEMLOCK=infinity$' '^#CPUAffinity=' '^RestartPreventExitStatus=.*\b6\b' \
            '^ExecStart=/usr/bin/vio-firmware --config /etc/vio-firmware/config.yaml$' \
            '^ExecStartPre=/usr/bin/vio-firmware --check-config /etc/vio-firmware/config.yaml$' '^KillSignal=SIGTERM$' \
            '^WantedBy=multi-user.target$'; do
  grep -Eq "$want" "$unit" || { echo "FAIL: unit lacks $want"; fail=1; }
done
[ "$fail" -eq 0 ] && echo "unit ok"
exit $fail
