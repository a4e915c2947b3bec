#!/bin/sh
# Soak runs of issue 7 (tests/firmware/soak_bench.cpp), by hand or from `ctest -L bench`:
#   tools/soak.sh BUILD_DIR max DURATION_S     replay DURATION_S of simulated data at max speed
#   tools/soak.sh BUILD_DIR loaded DURATION_S  at 1x real time with both cores loaded: stress-ng
#                                              --cpu 2 when installed (apt-get install stress-ng),
#                                              else soak_bench's own busy-loop threads (--load 2)
# The issue's figures: `max 3600` (1 hour at max speed) and `loaded 600` (10 minutes at 1x).
# Exit status: soak_bench's (1 when an assertion failed, see its header).
set -u
if [ $# -ne 3 ]; then
  echo "usage: $0 BUILD_DIR max|loaded DURATION_S" >&2
  exit 2
fi
bin="$1/bin/soak_bench"
if [ ! -x "$bin" ]; then
  echo "$0: $bin: not built (cmake --build $1 --target soak_bench)" >&2
  exit 2
fi
case "$2" in
  max)
    exec "$bin" --duration "$3" --speed max ;;
  loaded)
    if command -v stress-ng >/dev/null 2>&1; then
      stress-ng --cpu 2 --timeout 0 --quiet &
      load_pid=$!
      trap 'kill "$load_pid" 2>/dev/null' EXIT INT TERM
      echo "soak: load: stress-ng --cpu 2 (pid $load_pid)"
      "$bin" --duration "$3" --speed 1
      rc=$?
      kill "$load_pid" 2>/dev/null
      wait "$load_pid" 2>/dev/null
      exit $rc
    fi
    echo "soak: load: stress-ng not installed, 2 busy-loop threads in soak_bench"
    exec "$bin" --duration "$3" --speed 1 --load 2 ;;
  *)
    echo "$0: mode '$2': expected max or loaded" >&2
    exit 2 ;;
esac
