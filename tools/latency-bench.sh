#!/usr/bin/env bash
# Issue 5's latency and speed targets, measured (a benchmark: it prints figures, it asserts nothing).
#
#   tools/latency-bench.sh BUILD_DIR [DURATION_S [RUNS]]
#
# vio-sim renders a 752x480 mono dataset (corridor profile, seed 1, DURATION_S seconds, default 60;
# cached under BUILD_DIR/latency-bench/ and reused), then vio-firmware replays it (with --can-log, so
# every epoch goes through the CAN bus path, and --trajectory-out) RUNS times (default 1) in each case:
#   loaded-1x  --speed 1 while `stress-ng --cpu 2` keeps both cores busy (SCHED_OTHER load)
#   idle-1x    --speed 1 without load
#   idle-max   --speed max without load
# and prints one table (the median over the runs of each figure) with the issue's targets:
#   IMU sample -> CAN send latency (latency_imu_to_can_us of --stats-out) p99 <= 1 ms, p99.9 <= 2 ms
#   at 1x under load; pose output rate = IMU rate within 1 %; zero IMU samples dropped; replay at
#   --speed max >= 5x real time (data duration / wall time of the whole vio-firmware process).
# The pose rate is taken at the output, from the trajectory: (poses - 1) / (last - first pose time),
# against the dataset's IMU rate over the same span, so the estimator's start-up (no pose yet) does
# not count against it; "max gap" is the longest interval between two consecutive poses.
# Steal time is sampled beside each run: on a virtual machine the host may stop a vCPU (its timers
# with it) for tens of ms, which no priority inside the guest avoids.
# Exit status 0 unless a run (vio-sim, vio-firmware) failed or the arguments are wrong.
set -euo pipefail

if [ $# -lt 1 ] || [ $# -gt 3 ]; then
  echo "usage: $0 BUILD_DIR [DURATION_S [RUNS]]" >&2
  exit 2
fi
BUILD=$1
DURATION=${2:-60}
RUNS=${3:-1}
case "$DURATION" in '' | *[!0-9]*) echo "$0: DURATION_S '$DURATION': expected whole seconds" >&2; exit 2 ;; esac
case "$RUNS" in '' | *[!0-9]* | 0) echo "$0: RUNS '$RUNS': expected a positive whole number" >&2; exit 2 ;; esac
BIN=$BUILD/bin
for exe in vio-firmware vio-sim; do
  if [ ! -x "$BIN/$exe" ]; then
    echo "$0: $BIN/$exe: not built (cmake --build $BUILD --target $exe)" >&2
    exit 2
  fi
done
if ! command -v stress-ng >/dev/null 2>&1; then
  echo "$0: stress-ng not installed (apt-get install stress-ng): the loaded case needs it" >&2
  exit 2
fi

OUT=$BUILD/latency-bench
DATASET=$OUT/corridor-${DURATION}s-mono-seed1
mkdir -p "$OUT"

load_pid=""
steal_pid=""
stop_load() {
  if [ -n "$load_pid" ]; then
    kill "$load_pid" 2>/dev/null || true
    wait "$load_pid" 2>/dev/null || true
    load_pid=""
  fi
}
stop_all() {
  stop_load
  [ -z "$steal_pid" ] || kill "$steal_pid" 2>/dev/null || true
}
trap stop_all EXIT
trap 'stop_all; exit 130' INT TERM

if [ ! -f "$DATASET/.complete" ]; then
  echo "== rendering $DATASET: vio-sim --profile corridor --duration $DURATION --seed 1 (752x480 mono)"
  rm -rf "$DATASET"
  "$BIN/vio-sim" --out "$DATASET" --profile corridor --duration "$DURATION" --seed 1 >"$OUT/vio-sim.log"
  touch "$DATASET/.complete"
else
  echo "== dataset: $DATASET (cached)"
fi

# run CASE INDEX SPEED: one replay; its stats, CAN log, trajectory, output and wall time in $OUT.
run() {
  local name=$1 k=$2 speed=$3
  local base=$OUT/$name-$k
  local t0 t1
  # Steal time (the hypervisor running something else on a virtual CPU, /proc/stat field 8), sampled
  # every 10 ms: a latency outlier that coincides with a steal burst is the host's, not the firmware's.
  python3 - "$base.steal" <<'PY' &
import signal, sys, time
out = open(sys.argv[1], "w")
signal.signal(signal.SIGTERM, lambda *_: (out.flush(), sys.exit(0)))
prev = None
while True:
    with open("/proc/stat") as f:
        cpus = [int(l.split()[8]) for l in f if l.startswith("cpu") and l[3].isdigit()]
    if prev is not None:
        for c, (a, b) in enumerate(zip(prev, cpus)):
            if b > a:
                out.write("%.3f %d %d\n" % (time.clock_gettime(time.CLOCK_MONOTONIC), c, (b - a) * 10))
                out.flush()
    prev = cpus
    time.sleep(0.01)
PY
  steal_pid=$!
  t0=$(date +%s.%N)
  if ! "$BIN/vio-firmware" --replay "$DATASET" --mono --speed "$speed" --stats-out "$base.json" \
      --can-log "$base.can.log" --trajectory-out "$base.tum" >"$base.out" 2>&1; then
    kill "$steal_pid" 2>/dev/null || true
    echo "$0: vio-firmware failed in case $name (run $k), see $base.out:" >&2
    tail -5 "$base.out" >&2
    exit 1
  fi
  t1=$(date +%s.%N)
  kill "$steal_pid" 2>/dev/null || true
  wait "$steal_pid" 2>/dev/null || true
  steal_pid=""
  echo "$t0 $t1" | awk '{ printf "%.3f\n", $2 - $1 }' >"$base.wall"
  # Paced runs: the latency end to end, from the CAN log alone: CandumpLogBus stamps each frame with
  # the replay clock when send() takes it, and the epoch's State frame carries the IMU sample's time
  # (TimestampUs), so stamp - TimestampUs runs from the moment the sample fell due (a real IMU's
  # data-ready) to the send of the epoch's last frame, the IMU thread's own wake-up included.
  if [ "$speed" != max ]; then
    python3 - "$base.can.log" "$base.e2e.json" <<'PY'
import json, sys
lat, stamp, ts = [], None, None
def close():
    if ts is not None:
        lat.append(stamp - ts)
for line in open(sys.argv[1]):
    st, _, frame = line.split()
    cid, data = frame.split("#")
    t_us = int(st[1:-1].replace(".", ""))
    if cid == "300":  # VIO_State (base id 0x300): a new epoch
        close()
        ts = int.from_bytes(bytes.fromhex(data)[1:6], "little")
    stamp = t_us
close()
lat.sort()
def rank(p):
    return lat[max(0, -(-len(lat) * p // 1000) - 1)] if lat else None
json.dump({"n": len(lat), "p50": rank(500), "p99": rank(990), "p999": rank(999), "max": lat[-1] if lat else None},
          open(sys.argv[2], "w"))
PY
  fi
  rm -f "$base.can.log"  # 100+ MB per hour; what the table needs is extracted
}

for k in $(seq 1 "$RUNS"); do
  echo "== run $k/$RUNS: loaded-1x (stress-ng --cpu 2), idle-1x, idle-max"
  stress-ng --cpu 2 --timeout 0 --quiet &
  load_pid=$!
  sleep 1  # the load is up before the replay starts
  run loaded-1x "$k" 1
  stop_load
  sleep 1
  run idle-1x "$k" 1
  run idle-max "$k" max
done

python3 - "$OUT" "$DATASET" "$RUNS" <<'PY'
import json, math, os, statistics, sys
out, dataset, runs = sys.argv[1], sys.argv[2], int(sys.argv[3])
nan = float("nan")

imu_t = []
with open(dataset + "/mav0/imu0/data.csv") as f:
    for line in f:
        if line[:1].isdigit():
            imu_t.append(int(line.split(",", 1)[0]))
imu_span_s = (imu_t[-1] - imu_t[0]) * 1e-9
imu_rate = (len(imu_t) - 1) / imu_span_s

def imu_rate_between(t0, t1):
    n = sum(1 for t in imu_t if t0 <= t <= t1)
    return (n - 1) / ((t1 - t0) * 1e-9) if n > 1 and t1 > t0 else nan

def num(v):
    return nan if v is None else float(v)

def one(case, k):
    base = "%s/%s-%d" % (out, case, k)
    s = json.load(open(base + ".json"))
    lat = s["latency_imu_to_can_us"] or {}
    e2e = json.load(open(base + ".e2e.json")) if os.path.exists(base + ".e2e.json") else {}
    poses = []
    with open(base + ".tum") as f:
        for line in f:
            sec, _, frac = line.split(" ", 1)[0].partition(".")
            poses.append(int(sec) * 10**9 + int(frac.ljust(9, "0")))
    if len(poses) > 1:
        pose_rate = (len(poses) - 1) / ((poses[-1] - poses[0]) * 1e-9)
        ref_rate = imu_rate_between(poses[0], poses[-1])
        gap_ms = max(b - a for a, b in zip(poses, poses[1:])) * 1e-6
    else:
        pose_rate = ref_rate = gap_ms = nan
    wall = float(open(base + ".wall").read())
    steal = [int(l.split()[2]) for l in open(base + ".steal")] if os.path.exists(base + ".steal") else []
    r = {"pose_rate": pose_rate, "rate_err": (pose_rate / ref_rate - 1.0) * 100.0, "gap_ms": gap_ms,
         "imu_dropped": s["imu_dropped"], "frames_dropped": s["frames_dropped"],
         "can_failed": s["can_frames_failed"], "poses_not_written": s["poses_not_written"],
         "speedup_process": s["data_span_s"] / wall if wall > 0 else nan,
         "speedup_pipeline": s["data_span_s"] / s["wall_s"] if s["wall_s"] else nan,
         "wall": wall, "steal_ms": float(sum(steal)), "steal_burst_ms": float(max(steal, default=0)), "cpu": s.get("cpu_s", {}), "threads": s.get("threads", []),
         "frontend_ms": s.get("frontend_ms") or {}, "frame_cpu_ms": s.get("frame_cpu_ms") or {},
         "frame_processing_ms": s.get("frame_processing_ms") or {}}
    for q in ("p50", "p99", "p999", "max"):
        r["fw_" + q] = num(lat.get(q))
        r["e2e_" + q] = num(e2e.get(q))
    return r

def med(rows, key):
    vals = [r[key] for r in rows if not math.isnan(r[key])]
    return statistics.median(vals) if vals else nan

cases = [("loaded-1x", "1x, stress-ng --cpu 2"), ("idle-1x", "1x, no load"), ("idle-max", "max, no load")]
res = {c: [one(c, k) for k in range(1, runs + 1)] for c, _ in cases}

print()
print("Median of %d run(s) per case; dataset %s" % (runs, dataset))
print("(%d IMU samples, %.1f s, %.1f Hz; 752x480 mono, 20 Hz)" % (len(imu_t), imu_span_s, imu_rate))
print("IMU->CAN us: 'fw' = latency_imu_to_can_us of --stats-out (IMU thread's read -> last CAN send of the")
print("epoch); 'e2e' = from the CAN log (sample due -> send, the IMU thread's wake-up included). At --speed")
print("max the fw figure includes the publisher waiting for the estimator (lossless), not a latency.")
print("steal: time the hypervisor took the virtual CPUs during the run (/proc/stat), burst: the largest")
print("in one 10 ms sample; a vCPU stalled by the host delays its timers (the IMU thread's wake-up).")
hdr = ("%-22s %6s %6s %7s %7s | %6s %7s %7s | %8s %7s %6s %5s %5s %8s | %6s %6s" %
       ("case", "fw p50", "p99", "p99.9", "max", "e2e99", "p99.9", "max", "pose Hz", "vs IMU", "gap", "IMUdr",
        "frmdr", "speed-up", "steal", "burst"))
print(hdr)
print("-" * len(hdr))
def f0(v):
    return "-" if math.isnan(v) else "%.0f" % v
for c, label in cases:
    r = res[c]
    speed = "%.2fx" % med(r, "speedup_process") if c == "idle-max" else "-"
    print("%-22s %6s %6s %7s %7s | %6s %7s %7s | %8.2f %+6.2f%% %4.0fms %5d %5d %8s | %4.0fms %4.0fms" % (
        label, f0(med(r, "fw_p50")), f0(med(r, "fw_p99")), f0(med(r, "fw_p999")), f0(med(r, "fw_max")),
        f0(med(r, "e2e_p99")), f0(med(r, "e2e_p999")), f0(med(r, "e2e_max")), med(r, "pose_rate"),
        med(r, "rate_err"), med(r, "gap_ms"), max(x["imu_dropped"] for x in r),
        max(x["frames_dropped"] for x in r), speed, med(r, "steal_ms"), max(x["steal_burst_ms"] for x in r)))
if runs > 1:
    print()
    print("per run, fw p99 / p99.9 / max, e2e p99 / p99.9 / max (us); speed-up at max:")
    for c, label in cases:
        if c == "idle-max":
            print("  %-22s " % label + "; ".join("%.2fx" % x["speedup_process"] for x in res[c]))
        else:
            print("  %-22s " % label + "; ".join("%s/%s/%s, %s/%s/%s" % (
                f0(x["fw_p99"]), f0(x["fw_p999"]), f0(x["fw_max"]), f0(x["e2e_p99"]), f0(x["e2e_p999"]),
                f0(x["e2e_max"])) for x in res[c]))
    print("  steal ms (total/burst):")
    for c, label in cases:
        print("  %-22s " % label + "; ".join("%.0f/%.0f" % (x["steal_ms"], x["steal_burst_ms"]) for x in res[c]))

print()
L, I, M = res["loaded-1x"], res["idle-1x"], res["idle-max"]
worst = max((x["rate_err"] for x in L + I), key=abs)
targets = [
    ("IMU->CAN p99 <= 1 ms, 1x under load (fw, e2e)",
     med(L, "fw_p99") <= 1000 and med(L, "e2e_p99") <= 1000, "%s, %s us" % (f0(med(L, "fw_p99")), f0(med(L, "e2e_p99")))),
    ("IMU->CAN p99.9 <= 2 ms, 1x under load (fw, e2e)",
     med(L, "fw_p999") <= 2000 and med(L, "e2e_p999") <= 2000,
     "%s, %s us" % (f0(med(L, "fw_p999")), f0(med(L, "e2e_p999")))),
    ("pose rate = IMU rate within 1 % (1x runs)", all(abs(x["rate_err"]) <= 1.0 for x in L + I), "worst %+.2f %%" % worst),
    ("zero IMU samples dropped (all runs)", all(x["imu_dropped"] == 0 for x in L + I + M),
     "%d dropped" % sum(x["imu_dropped"] for x in L + I + M)),
    ("--speed max >= 5x real time (process wall)", med(M, "speedup_process") >= 5.0,
     "%.2fx (wall %.1f s incl. dataset open; pipeline alone %.2fx)" % (
         med(M, "speedup_process"), med(M, "wall"), med(M, "speedup_pipeline"))),
]
for name, ok, fig in targets:
    print("  %-50s %-7s %s" % (name, "met" if ok else "MISSED", fig))

print()
print("--speed max, where the wall time goes (median over runs): wall %.1f s" % med(M, "wall"))
names = sorted({n for x in M for n in x["cpu"]})
print("  CPU s: " + ", ".join("%s %.2f" % (n, statistics.median(x["cpu"].get(n, 0.0) for x in M)) for n in names) +
      " ('total' includes the replay's PNG loader, the CAN log writer and the health thread)")
def mq(rows, key, q):
    v = [x[key].get(q) for x in rows if x[key].get(q) is not None]
    return statistics.median(v) if v else nan
print("  per frame ms p50/p99: front end (wall) %.1f/%.1f, front end + smoother CPU %.1f/%.1f, wall %.1f/%.1f" % (
    mq(M, "frontend_ms", "p50"), mq(M, "frontend_ms", "p99"), mq(M, "frame_cpu_ms", "p50"),
    mq(M, "frame_cpu_ms", "p99"), mq(M, "frame_processing_ms", "p50"), mq(M, "frame_processing_ms", "p99")))
other = [(x["can_failed"], x["poses_not_written"]) for x in L + I + M]
print("CAN frames failed (max over runs): %d; poses not written: %d" % (max(a for a, _ in other),
                                                                       max(b for _, b in other)))
print("threads (loaded-1x, run 1):")
for t in L[0]["threads"]:
    print("  " + t)
print("files: %s/{loaded-1x,idle-1x,idle-max}-N.{json,e2e.json,tum,out,wall,steal}" % out)
PY
