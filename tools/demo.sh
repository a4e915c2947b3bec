#!/usr/bin/env bash
# make demo: the main job on an embedded default. Generates a synthetic EuRoC-format dataset with
# vio-sim (a wheeled robot in a corridor, 30 s, fixed seed, so every machine replays the same bytes),
# replays it through vio-firmware at maximum speed, and prints what the run achieved.
set -euo pipefail
BUILD=${1:-build/release}
BIN=$BUILD/bin
OUT=$BUILD/demo
DATASET=$OUT/corridor-30s
mkdir -p "$OUT"

if [ ! -f "$DATASET/.complete" ]; then
  echo "== generating the demo dataset (vio-sim --profile corridor --duration 30 --seed 1)"
  rm -rf "$DATASET"
  "$BIN/vio-sim" --out "$DATASET" --profile corridor --duration 30 --seed 1
  touch "$DATASET/.complete"
fi

echo "== replaying it through the real-time pipeline (vio-firmware --replay --speed max)"
"$BIN/vio-firmware" --replay "$DATASET" --speed max --stats-out "$OUT/stats.json"
echo "== statistics: $OUT/stats.json"
