#!/bin/sh
# Valgrind memcheck of vio-firmware on a short replay (issue 7):
#   tools/valgrind-replay.sh BUILD_DIR [WORK_DIR] [DURATION_S]
# Simulates DURATION_S (default 3) of the corridor with vio-sim (cameras 376x240), replays it at max
# speed through vio-firmware under memcheck (--error-exitcode, full leak check, definite and
# indirect leaks are errors) and checks that the run itself succeeded and wrote its outputs.
# Exit: 0 clean; 1 memcheck errors or a failed run (the report is in WORK_DIR/memcheck.log);
# 2 usage; 77 valgrind not installed (apt-get install valgrind).
set -u
if [ $# -lt 1 ]; then
  echo "usage: $0 BUILD_DIR [WORK_DIR] [DURATION_S]" >&2
  exit 2
fi
build=$1
work=${2:-$build/valgrind-replay}
duration=${3:-3}
if ! command -v valgrind >/dev/null 2>&1; then
  echo "SKIP: valgrind not installed (apt-get install valgrind)"
  exit 77
fi
for b in vio-sim vio-firmware; do
  if [ ! -x "$build/bin/$b" ]; then
    echo "$0: $build/bin/$b: not built" >&2
    exit 2
  fi
done
rm -rf "$work"
mkdir -p "$work"
"$build/bin/vio-sim" --out "$work/data" --duration "$duration" --downscale 2 --seed 3 >"$work/sim.log" 2>&1 || {
  echo "FAIL: vio-sim (see $work/sim.log)"; cat "$work/sim.log"; exit 1; }
valgrind --tool=memcheck --error-exitcode=99 --leak-check=full --errors-for-leak-kinds=definite,indirect \
  --show-leak-kinds=definite,indirect --track-origins=yes --num-callers=30 --log-file="$work/memcheck.log" \
  "$build/bin/vio-firmware" --replay "$work/data" --speed max --quiet \
  --trajectory-out "$work/trajectory.tum" --stats-out "$work/stats.json" >"$work/firmware.log" 2>&1
rc=$?
errors=$(sed -n 's/.*ERROR SUMMARY: \([0-9]*\) errors.*/\1/p' "$work/memcheck.log" | tail -n 1)
definite=$(sed -n 's/.*definitely lost: \([0-9,]*\) bytes.*/\1/p' "$work/memcheck.log" | tail -n 1)
indirect=$(sed -n 's/.*indirectly lost: \([0-9,]*\) bytes.*/\1/p' "$work/memcheck.log" | tail -n 1)
possible=$(sed -n 's/.*possibly lost: \([0-9,]*\) bytes.*/\1/p' "$work/memcheck.log" | tail -n 1)
poses=$(grep -c . "$work/trajectory.tum" 2>/dev/null || echo 0)
echo "memcheck: exit $rc, errors ${errors:-?}, definitely lost ${definite:-0} B, indirectly lost ${indirect:-0} B," \
  "possibly lost ${possible:-0} B; $poses poses written; log $work/memcheck.log"
if [ "$rc" -eq 99 ]; then
  echo "FAIL: memcheck found errors:"
  grep -E '^==[0-9]+== (Invalid|Conditional|Use of|Syscall|Mismatched|Source and|Argument|[0-9,]+ .*(definitely|indirectly) lost)' \
    "$work/memcheck.log" | sort | uniq -c | sort -rn | head -n 20
  exit 1
fi
if [ "$rc" -ne 0 ]; then
  echo "FAIL: vio-firmware exited $rc under valgrind:"
  tail -n 20 "$work/firmware.log"
  exit 1
fi
if [ ! -s "$work/stats.json" ] || [ "$poses" -lt 100 ]; then
  echo "FAIL: outputs missing (stats.json, trajectory.tum with >= 100 poses)"
  exit 1
fi
echo "PASS: memcheck clean"
