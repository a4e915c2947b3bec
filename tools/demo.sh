#!/usr/bin/env bash
# make demo: the main job on an embedded default. vio-sim generates a EuRoC-format dataset (a wheeled
# robot in a corridor, 20 s, stereo, fixed seed: every machine replays the same bytes); vio-firmware replays
# it through the real-time pipeline, once as fast as it goes and once in real time (for honest
# latencies), writing the CAN log and the trajectory; vio-eval scores the trajectory against the
# simulator's exact ground truth.
set -euo pipefail
BUILD=${1:-build/release}
BIN=$BUILD/bin
OUT=$BUILD/demo
DATASET=$OUT/corridor-20s-stereo
mkdir -p "$OUT"

if [ ! -f "$DATASET/.complete" ]; then
  echo "== 1. generating the demo dataset: vio-sim --profile corridor --duration 20 --seed 1 --stereo"
  rm -rf "$DATASET"
  "$BIN/vio-sim" --out "$DATASET" --profile corridor --duration 20 --seed 1 --stereo
  touch "$DATASET/.complete"
else
  echo "== 1. demo dataset already generated: $DATASET"
fi

echo
echo "== 2. replay at maximum speed: vio-firmware --replay $DATASET --speed max"
"$BIN/vio-firmware" --replay "$DATASET" --speed max --stats-out "$OUT/stats-max.json" \
  --trajectory-out "$OUT/trajectory.tum" --can-log "$OUT/can.log"

echo
echo "== 3. replay in real time (latency and pose rate as on the board): --speed 1"
"$BIN/vio-firmware" --replay "$DATASET" --speed 1 --stats-out "$OUT/stats-1x.json" --can-log "$OUT/can-1x.log" --quiet
python3 - "$OUT/stats-1x.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
lat = s["latency_imu_to_can_us"] or {}
print("pose rate %.1f Hz (IMU 200 Hz), %d poses, %d CAN frames out, %d failed, %d IMU samples dropped"
      % (s["pose_rate_hz"] or 0, s["poses_out"], s["can_frames_out"], s["can_frames_failed"], s["imu_dropped"]))
print("IMU sample -> CAN send latency: p50 %s us, p99 %s us, p99.9 %s us, max %s us"
      % (lat.get("p50"), lat.get("p99"), lat.get("p999"), lat.get("max")))
print("status share: " + ", ".join("%s %.1f %%" % (k, 100 * v) for k, v in s["status_share"].items()))
fp = s["frame_processing_ms"] or {}
print("frame processing (front end + smoother): p50 %s ms, p99 %s ms; estimator resets %d"
      % (fp.get("p50"), fp.get("p99"), s["reset_count"]))
PY

echo
echo "== 4. accuracy against the simulator's ground truth: vio-eval --align posyaw"
"$BIN/vio-eval" --gt "$DATASET/mav0/state_groundtruth_estimate0/data.csv" --est "$OUT/trajectory.tum" \
  --align posyaw --json "$OUT/eval.json" --plot "$OUT/eval.png" || true

echo
echo "== 5. one pose epoch from the CAN log (epoch 2000, 10 s in), decoded by the C99 consumer of vio_can.h"
awk '/ 300#/ { n++ } n == 2000' "$OUT/can.log" | "$BIN/vio-can-decode-candump" | grep -v '^summary'

echo
echo "Estimator: static start, then stereo visual-inertial smoothing (front end + fixed-lag smoother);"
echo "status inertial_only whenever vision does not support the state. (--mono replays cam0 only: a"
echo "straight corridor at nearly constant speed leaves monocular scale weakly observable.)"
echo "Files: $OUT (stats-*.json, trajectory.tum, can.log, eval.json, eval.png)."
