#!/usr/bin/env python3
"""CTest: tools/vio-can-monitor decodes the candump logs written by CandumpLogWriter (can_log_fixture)
and reproduces the input poses within the DBC resolution; it counts dropped epochs and mixed frames.

usage: can_monitor_test.py <vio-can-monitor> <fixture dir> <work dir>
Exit 77 (CTest SKIP_RETURN_CODE) when python3-can is not installed for this python3."""

import math
import os
import subprocess
import sys

SKIP = 77


def read_tum(path):
    rows = []
    with open(path, encoding="utf-8") as f:
        for no, line in enumerate(f, 1):
            v = line.split()
            if len(v) != 8:
                raise SystemExit(f"{path}:{no}: expected 8 columns, got {len(v)}")
            rows.append([float(x) for x in v])
    return rows


def angle(q1, q2):
    d = abs(sum(a * b for a, b in zip(q1, q2)))
    n = math.sqrt(sum(a * a for a in q1) * sum(b * b for b in q2))
    return 2.0 * math.acos(min(1.0, d / n))


def run_monitor(monitor, log, tum=None, strict=True):
    cmd = [sys.executable, monitor, "--log", log, "--quiet"]
    if tum:
        cmd += ["--tum", tum]
    if strict:
        cmd.append("--strict")
    r = subprocess.run(cmd, capture_output=True, text=True)
    summary = {}
    for line in r.stderr.splitlines():
        if line.startswith("summary:"):
            summary = dict(kv.split("=") for kv in line.split()[1:])
    return r.returncode, {k: int(v) for k, v in summary.items()}, r.stderr


def compare(expected, got, quat_tol, label):
    failures = 0
    if len(got) != len(expected):
        print(f"{label}: {len(got)} poses decoded, {len(expected)} expected")
        return 1
    worst_p = worst_q = worst_t = 0.0
    for e, g in zip(expected, got):
        worst_t = max(worst_t, abs(e[0] - g[0]))
        worst_p = max(worst_p, max(abs(a - b) for a, b in zip(e[1:4], g[1:4])))
        worst_q = max(worst_q, angle(e[4:8], g[4:8]))
    # TUM time is printed in us (the protocol's resolution), position in mm.
    if worst_t > 0.5e-6:
        print(f"{label}: time off by {worst_t} s")
        failures += 1
    if worst_p > 0.0005 + 1e-9:
        print(f"{label}: position off by {worst_p} m (> half a mm step)")
        failures += 1
    if worst_q > quat_tol:
        print(f"{label}: orientation off by {worst_q} rad (> {quat_tol})")
        failures += 1
    print(f"{label}: {len(got)} poses, worst |dt| {worst_t:.2g} s, |dp| {worst_p * 1000:.3f} mm, "
          f"angle {math.degrees(worst_q):.4f} deg (bound {math.degrees(quat_tol):.4f})")
    return failures


def main():
    if len(sys.argv) != 4:
        print(__doc__)
        return 2
    monitor, fixture, work = sys.argv[1:]
    try:
        import can  # noqa: F401
    except ImportError:
        print(f"SKIP: python3-can is not installed for {sys.executable} (Debian: apt-get install python3-can)")
        return SKIP
    os.makedirs(work, exist_ok=True)
    expected = read_tum(os.path.join(fixture, "can_fixture_expected.tum"))
    failures = 0

    # Classic frames: 4 x 14-bit quaternion, bound 4 * half step (README); FD: 4 x 16 bit.
    for log, tol, label in (("can_fixture.log", 4 * 0.5 / 8191, "classic"),
                            ("can_fixture_fd.log", 4 * 0.5 / 32767, "fd")):
        out = os.path.join(work, f"monitor_{label}.tum")
        rc, s, err = run_monitor(monitor, os.path.join(fixture, log), out)
        if rc != 0:
            print(f"{label}: monitor exit {rc}:\n{err}")
            failures += 1
            continue
        key = "complete" if label == "classic" else "fd_epochs"
        if s.get(key) != len(expected) or s.get("seq_gaps") or s.get("mixed") or s.get("incomplete"):
            print(f"{label}: unexpected counters {s}")
            failures += 1
        failures += compare(expected, read_tum(out), tol, label)

    # Drop every frame of epochs with Seq 10, 11 and 12 (three missing epochs, one gap), and move one
    # PositionX frame into the next epoch (one mixed frame, one incomplete epoch).
    with open(os.path.join(fixture, "can_fixture.log"), encoding="utf-8") as f:
        lines = f.readlines()
    kept, moved = [], None
    for i, line in enumerate(lines):
        seq = int(line.split()[2].split("#")[1][0:2], 16)
        if i < 7 * 40 and seq in (10, 11, 12):
            continue
        if moved is None and seq == 20 and line.split()[2].startswith("301#"):
            moved = line
            continue
        kept.append(line)
        if moved is not None and moved != "done" and seq == 21 and line.split()[2].startswith("300#"):
            kept.append(moved)
            moved = "done"
    broken = os.path.join(work, "broken.log")
    with open(broken, "w", encoding="utf-8") as f:
        f.writelines(kept)
    rc, s, err = run_monitor(monitor, broken)
    want = {"seq_gaps": 1, "missing_epochs": 3, "mixed": 1, "incomplete": 1, "complete": len(expected) - 4}
    got = {k: s.get(k) for k in want}
    if rc != 1 or got != want:
        print(f"damaged log: exit {rc} (want 1 with --strict), counters {got}, want {want}\n{err}")
        failures += 1
    else:
        print(f"damaged log: {got}")

    # Bad input is a clear error, not a traceback.
    bad = os.path.join(work, "bad.log")
    with open(bad, "w", encoding="utf-8") as f:
        f.write("this is not a candump line\n")
    rc, s, err = run_monitor(monitor, bad)
    if rc != 2 or "bad.log" not in err or "Traceback" in err:
        print(f"bad log: exit {rc}, stderr: {err}")
        failures += 1
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
