#!/usr/bin/env bash
# compare.sh: OpenVINS and vio-firmware side by side on the same vio-sim datasets (issue 4).
#
#   tools/peers/openvins/compare.sh --runner PATH/openvins_euroc_runner \
#       --ov-config OPEN_VINS/config/euroc_mav/estimator_config.yaml [options] SEQ...
#
# For each EuRoC sequence name (V1_01_easy, MH_01_easy, ...) the dataset is rendered exactly as
# tools/vio-bench renders it (vio-sim --trajectory ../shared/data/groundtruth/euroc/<SEQ>.txt --seed 1
# --stereo; the bench's cache build/bench/data/<SEQ>-seed1 is reused when complete, otherwise it is
# rendered into --data). Then per mode (mono, stereo) it runs
#   ours:   vio-firmware --replay DIR --speed max [--mono] --trajectory-out --stats-out
#   theirs: openvins_euroc_runner --dataset DIR --config <ov-config> [--mono] --out --stats-out
# one after the other (never both at once: they would share the cores), scores both with
#   vio-eval --gt DIR/mav0/state_groundtruth_estimate0/data.csv --est X.tum --align posyaw --json J
# and prints one table row per sequence, mode and estimator.
#
# Columns: ATE = translation ATE rmse (m), rot = rotation ATE rmse (deg), both posyaw-aligned over all
# matched poses (ours: IMU rate on the IMU clock; OpenVINS: one pose per camera update, stamped on
# the IMU clock with its estimated camera-IMU offset; the row "vio-firmware at <openvins> pose times"
# scores our poses nearest to OpenVINS's pose times only); poses = matched poses; frame ms = CPU per
# camera frame p50/p99 (ours: the estimator thread's, `frame_cpu_ms`; OpenVINS: the process CPU
# over each feed_measurement_camera call, all frames fed, its OpenCV/stereo threads included);
# wall ms = wall time per frame p50 (ours: `frame_processing_ms`); CPU x = the whole process's
# CPU time over the data span (both include PNG decoding); init s = data time to the first pose.
#
# Options:
#   --runner PATH     openvins_euroc_runner (default $OPENVINS_RUNNER)
#   --ov-config PATH  OpenVINS estimator config (default $OPENVINS_CONFIG)
#   --bin DIR         vio-sim, vio-firmware, vio-eval (default build/release/bin)
#   --gt-dir DIR      EuRoC TUM ground truth <SEQ>.txt (default ../shared/data/groundtruth/euroc)
#   --data DIR        render cache when the bench's is absent (default build/peers/data)
#   --out DIR         per-run outputs (default build/peers/openvins)
#   --modes LIST      mono,stereo (default both)
#   --ov-init-imu-thresh LIST
#                     OpenVINS variants: 'config' (the config as it is) and/or values of
#                     init_imu_thresh (m/s^2) that replace the config's; one OpenVINS row each
#                     (default config)
#   --reuse           take the trajectories and statistics already in --out instead of running
#                     an estimator again (to re-score or re-tabulate)
#   --json FILE       also write all rows as a JSON list
# Exit status: 0 when every run produced a scored trajectory, 1 otherwise (the table still prints).
set -uo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../../.." && pwd)
RUNNER=${OPENVINS_RUNNER:-}
OV_CONFIG=${OPENVINS_CONFIG:-}
BIN=$ROOT/build/release/bin
GT_DIR=$ROOT/../shared/data/groundtruth/euroc
BENCH_DATA=$ROOT/build/bench/data
DATA=$ROOT/build/peers/data
OUT=$ROOT/build/peers/openvins
MODES=mono,stereo
OV_THRESH=config
OV_VERBOSITY=INFO  # the initialiser says why it waits at INFO; the log keeps it
JSON=
REUSE=0
SEQS=()

usage() { sed -n '2,/^set -uo/p' "${BASH_SOURCE[0]}" | sed '$d' | sed 's/^# \{0,1\}//'; }
die() { echo "compare.sh: $*" >&2; exit 2; }

while [ $# -gt 0 ]; do
  case $1 in
    --runner) RUNNER=${2:?--runner needs a path}; shift 2 ;;
    --ov-config) OV_CONFIG=${2:?--ov-config needs a path}; shift 2 ;;
    --bin) BIN=${2:?--bin needs a directory}; shift 2 ;;
    --gt-dir) GT_DIR=${2:?--gt-dir needs a directory}; shift 2 ;;
    --data) DATA=${2:?--data needs a directory}; shift 2 ;;
    --out) OUT=${2:?--out needs a directory}; shift 2 ;;
    --modes) MODES=${2:?--modes needs mono,stereo}; shift 2 ;;
    --ov-init-imu-thresh) OV_THRESH=${2:?--ov-init-imu-thresh needs config and/or numbers}; shift 2 ;;
    --reuse) REUSE=1; shift ;;
    --json) JSON=${2:?--json needs a file}; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    -*) die "unknown option '$1' (see --help)" ;;
    *) SEQS+=("$1"); shift ;;
  esac
done
[ ${#SEQS[@]} -gt 0 ] || die "no sequence given (e.g. V1_01_easy MH_01_easy); see --help"
[ -n "$RUNNER" ] && [ -x "$RUNNER" ] || die "--runner '$RUNNER' is not an executable (build it: tools/peers/openvins/README.md)"
[ -n "$OV_CONFIG" ] && [ -f "$OV_CONFIG" ] || die "--ov-config '$OV_CONFIG' is not a file (open_vins/config/euroc_mav/estimator_config.yaml)"
for b in vio-sim vio-firmware vio-eval; do
  [ -x "$BIN/$b" ] || die "$BIN/$b missing (build the release preset, or pass --bin)"
done
IFS=, read -r -a MODE_LIST <<<"$MODES"
for m in "${MODE_LIST[@]}"; do
  [ "$m" = mono ] || [ "$m" = stereo ] || die "--modes: '$m' is neither mono nor stereo"
done
IFS=, read -r -a OV_VARIANTS <<<"$OV_THRESH"
for v in "${OV_VARIANTS[@]}"; do
  [ "$v" = config ] || [[ $v =~ ^[0-9]*\.?[0-9]+$ ]] || die "--ov-init-imu-thresh: '$v' is neither config nor a number"
done
mkdir -p "$OUT" || die "cannot create $OUT"
ROWS=$OUT/rows.jsonl
: >"$ROWS"
log() { echo "$*" >&2; }

# The dataset directory of one sequence, rendered as tools/vio-bench does when not cached.
dataset() {
  local seq=$1 name="$1-seed1"
  if [ -f "$BENCH_DATA/$name/.complete" ]; then
    echo "$BENCH_DATA/$name"; return 0
  fi
  if [ ! -f "$DATA/$name/.complete" ]; then
    local gt=$GT_DIR/$seq.txt
    [ -f "$gt" ] || { log "  ground truth $gt not found (--gt-dir)"; return 1; }
    log "  rendering $name: vio-sim --out $DATA/$name --trajectory $gt --seed 1 --stereo"
    rm -rf "${DATA:?}/$name" && mkdir -p "$DATA" || return 1
    if ! "$BIN/vio-sim" --out "$DATA/$name" --trajectory "$gt" --seed 1 --stereo >"$DATA/$name.sim.log" 2>&1; then
      log "  vio-sim failed, see $DATA/$name.sim.log"; return 1
    fi
    touch "$DATA/$name/.complete"
  fi
  echo "$DATA/$name"
}

# Why OpenVINS' initialiser kept waiting: its last [init]/[init-s] message (INFO level) in the log.
init_reason() {
  local msg
  msg=$(grep -a -E '\[init(-s)?\]' "$1" | tail -1 | sed -e 's/\x1b\[[0-9;]*m//g' -e 's/^ *//')
  echo "${msg:-no initialiser message}"
}

# reused TRAJ STATS: with --reuse, whether this run's outputs exist already (then it is not run again).
reused() {
  [ "$REUSE" = 1 ] && [ -e "$1" ] && [ -s "$2" ] && { log "    (reusing $1)"; return 0; }
  return 1
}

# at_times OURS_TUM REF_TUM OUT_TUM: the poses of OURS nearest (within 2.5 ms, half an IMU period)
# to each time of REF.
at_times() {
  python3 - "$@" <<'PY'
import bisect, sys
ours = [l.split() for l in open(sys.argv[1]) if l.strip() and not l.startswith("#")]
ts = [float(r[0]) for r in ours]
n = 0
with open(sys.argv[3], "w") as out:
    for l in open(sys.argv[2]):
        if not l.strip() or l.startswith("#"):
            continue
        t = float(l.split()[0])
        k = bisect.bisect_left(ts, t)
        best = min((j for j in (k - 1, k) if 0 <= j < len(ts)), key=lambda j: abs(ts[j] - t), default=None)
        if best is not None and abs(ts[best] - t) <= 0.0025:
            out.write(" ".join(ours[best]) + "\n")
            n += 1
sys.exit(0 if n > 0 else 1)
PY
}

# score EST_TUM DATASET JSON_OUT LOG: vio-eval posyaw against the dataset's ground truth.
score() {
  "$BIN/vio-eval" --gt "$2/mav0/state_groundtruth_estimate0/data.csv" --est "$1" --align posyaw --json "$3" >"$4" 2>&1
}

# row SEQ MODE ESTIMATOR STATUS [EVAL_JSON STATS_JSON]: one JSON line into $ROWS.
row() {
  python3 - "$@" >>"$ROWS" <<'PY'
import json, sys
seq, mode, est, status = sys.argv[1:5]
r = {"sequence": seq, "mode": mode, "estimator": est, "ok": status == "ok"}
if status != "ok":
    r["error"] = status
else:
    e, s = json.load(open(sys.argv[5])), json.load(open(sys.argv[6]))
    r.update(ate_m=e["ate_translation_m"]["rmse"], rot_deg=e["ate_rotation_deg"]["rmse"],
             matched=e.get("matched_poses", e.get("matches")), length_m=e.get("length_m"))
    if " at " in est:  # our run re-scored on OpenVINS's pose times: its costs are in the row above
        r.update(frame_cpu_ms_p50=None, frame_cpu_ms_p99=None, frame_wall_ms_p50=None, cpu_ratio=None,
                 init_time_s=None, resets=None)
    elif est == "vio-firmware":
        cpu, wall, span = s.get("frame_cpu_ms") or {}, s.get("frame_processing_ms") or {}, s.get("data_span_s") or 0
        r.update(frame_cpu_ms_p50=cpu.get("p50"), frame_cpu_ms_p99=cpu.get("p99"), frame_wall_ms_p50=wall.get("p50"),
                 cpu_ratio=s["cpu_s"]["total"] / span if span else None, init_time_s=s.get("init_time_s"),
                 resets=s.get("reset_count"))
    else:
        cpu, wall = s.get("frame_cpu_ms") or {}, s.get("frame_wall_ms") or {}
        r.update(frame_cpu_ms_p50=cpu.get("p50"), frame_cpu_ms_p99=cpu.get("p99"), frame_wall_ms_p50=wall.get("p50"),
                 cpu_ratio=s.get("cpu_ratio"), init_time_s=s.get("init_time_s"), resets=None)
print(json.dumps(r))
PY
}

failed=0
for seq in "${SEQS[@]}"; do
  log "== $seq"
  if ! dir=$(dataset "$seq"); then
    for m in "${MODE_LIST[@]}"; do
      row "$seq" "$m" vio-firmware "dataset could not be rendered"; row "$seq" "$m" openvins "dataset could not be rendered"
    done
    failed=1; continue
  fi
  log "  dataset $dir"
  for m in "${MODE_LIST[@]}"; do
    res=$OUT/$seq-$m
    mkdir -p "$res"
    flag=(); [ "$m" = mono ] && flag=(--mono)

    log "  $m: vio-firmware"
    if reused "$res/ours.tum" "$res/ours-stats.json" ||
       "$BIN/vio-firmware" --replay "$dir" --speed max "${flag[@]}" --trajectory-out "$res/ours.tum" \
         --stats-out "$res/ours-stats.json" --quiet >"$res/ours.log" 2>&1; then
      if score "$res/ours.tum" "$dir" "$res/ours-eval.json" "$res/ours-eval.log"; then
        row "$seq" "$m" vio-firmware ok "$res/ours-eval.json" "$res/ours-stats.json"
      else
        row "$seq" "$m" vio-firmware "vio-eval exit $? ($res/ours-eval.log)"; failed=1
      fi
    else
      row "$seq" "$m" vio-firmware "vio-firmware exit $? ($res/ours.log)"; failed=1
    fi

    for v in "${OV_VARIANTS[@]}"; do
      if [ "$v" = config ]; then
        name=openvins; tag=openvins; thr=()
      else
        name="openvins init_imu_thresh=$v"; tag=openvins-thr$v; thr=(--init-imu-thresh "$v")
      fi
      log "  $m: $name"
      if reused "$res/$tag.tum" "$res/$tag-stats.json"; then
        rc=$(python3 -c 'import json,sys; print(0 if json.load(open(sys.argv[1]))["initialised"] else 4)' "$res/$tag-stats.json")
      else
        "$RUNNER" --dataset "$dir" --config "$OV_CONFIG" "${flag[@]}" "${thr[@]}" --out "$res/$tag.tum" \
          --stats-out "$res/$tag-stats.json" --verbosity "$OV_VERBOSITY" >"$res/$tag.log" 2>&1
        rc=$?
      fi
      if [ $rc -eq 0 ]; then
        if score "$res/$tag.tum" "$dir" "$res/$tag-eval.json" "$res/$tag-eval.log"; then
          row "$seq" "$m" "$name" ok "$res/$tag-eval.json" "$res/$tag-stats.json"
          # Ours again on the same pose times (OpenVINS starts after its take-off wait, at camera
          # rate): the ATE difference is then not one of which stretch of the run was scored.
          if [ -s "$res/ours.tum" ] && at_times "$res/ours.tum" "$res/$tag.tum" "$res/ours-at-$tag.tum" &&
             score "$res/ours-at-$tag.tum" "$dir" "$res/ours-at-$tag-eval.json" "$res/ours-at-$tag-eval.log"; then
            row "$seq" "$m" "vio-firmware at $name pose times" ok "$res/ours-at-$tag-eval.json" "$res/ours-stats.json"
          fi
        else
          row "$seq" "$m" "$name" "vio-eval exit $? ($res/$tag-eval.log)"; failed=1
        fi
      elif [ $rc -eq 4 ]; then
        row "$seq" "$m" "$name" "never initialised: $(init_reason "$res/$tag.log") ($res/$tag.log)"; failed=1
      else
        row "$seq" "$m" "$name" "runner exit $rc ($res/$tag.log)"; failed=1
      fi
    done
  done
done

python3 - "$ROWS" "${JSON:-}" <<'PY'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
f = lambda v, p: "-" if v is None else p % v
print("| sequence | mode | estimator | ATE m | rot deg | poses | frame ms p50/p99 | wall ms p50 | CPU x | init s |")
print("|---|---|---|---|---|---|---|---|---|---|")
for r in rows:
    if not r["ok"]:
        print("| %s | %s | %s | %s | | | | | | |" % (r["sequence"], r["mode"], r["estimator"], r["error"]))
        continue
    print("| %s | %s | %s | %.3f | %.2f | %s | %s/%s | %s | %s | %s |" % (
        r["sequence"], r["mode"], r["estimator"], r["ate_m"], r["rot_deg"], f(r["matched"], "%d"),
        f(r["frame_cpu_ms_p50"], "%.1f"), f(r["frame_cpu_ms_p99"], "%.1f"), f(r["frame_wall_ms_p50"], "%.1f"),
        f(r["cpu_ratio"], "%.2f"), f(r["init_time_s"], "%.1f")))
if len(sys.argv) > 2 and sys.argv[2]:
    json.dump(rows, open(sys.argv[2], "w"), indent=1)
PY
exit $failed
