#!/bin/sh
# Runs the fault matrix (CTest label `faults`) and writes the README's fault table as Markdown:
#   tools/fault-table.sh BUILD_DIR [OUT.md] [extra ctest args...]
# Each fault case prints one line "FAULT-TABLE | case | expectation | measured" (see
# tests/firmware/fault_case_support.hpp); a test that prints none gets a row with its name and result.
# A failed test is marked FAILED in its row; with OUT.md the full ctest output is kept in OUT.md.log.
# Exit status: ctest's (0 when every case passed).
set -u
if [ $# -lt 1 ]; then
  echo "usage: $0 BUILD_DIR [OUT.md] [extra ctest args...]" >&2
  exit 2
fi
build=$1
out=${2:--}
[ $# -ge 2 ] && shift 2 || shift 1
if [ ! -f "$build/CTestTestfile.cmake" ]; then
  echo "$0: $build: not a configured build directory (no CTestTestfile.cmake)" >&2
  exit 2
fi
if [ "$out" = "-" ]; then
  log=$(mktemp)
  trap 'rm -f "$log"' EXIT
else
  log="$out.log"  # the whole ctest -V output, kept beside the table
fi
ctest --test-dir "$build" -L faults -V --output-on-failure "$@" >"$log" 2>&1
rc=$?
python3 - "$log" "$out" "$rc" <<'EOF'
import re
import sys

log_path, out_path, rc = sys.argv[1], sys.argv[2], int(sys.argv[3])
rows = {}      # test number -> list of (case, expectation, measured)
names = {}     # test number -> name
results = {}   # test number -> Passed / Failed / ...
order = []
row_re = re.compile(r"^(\d+): FAULT-TABLE \| (.*?) \| (.*?) \| (.*)$")
result_re = re.compile(r"^\s*\d+/\d+ Test\s+#(\d+): (\S+) \.+\**\s*([A-Za-z*() ]+?)\s+[\d.]+ sec")
with open(log_path, encoding="utf-8", errors="replace") as f:
    for line in f:
        line = line.rstrip("\n")
        m = row_re.match(line)
        if m:
            n = int(m.group(1))
            rows.setdefault(n, []).append((m.group(2), m.group(3), m.group(4)))
            continue
        m = result_re.match(line)
        if m:
            n = int(m.group(1))
            names[n] = m.group(2)
            results[n] = m.group(3).replace("*", "").strip()
            order.append(n)

def cell(text):
    return text.replace("|", "\\|").strip()

lines = ["| case | expectation | measured |", "|---|---|---|"]
for n in order:
    ok = results[n] == "Passed"
    mark = "" if ok else f" **{results[n].upper()}** ({names[n]})"
    if "Disabled" in results[n]:
        lines.append(f"| {cell(names[n])} | see the test's comment | disabled: a known bug, reported |")
        continue
    if n in rows:
        for case, expectation, measured in rows[n]:
            lines.append(f"| {cell(case)} | {cell(expectation)} | {cell(measured)}{mark} |")
    else:
        lines.append(f"| {cell(names[n])} | see the test's assertions | {results[n]} |")
if not order:
    lines.append("| (no fault test ran: is the build configured and built?) | | |")
text = "\n".join(lines) + "\n"
passed = sum(1 for n in order if results[n] == "Passed")
disabled = sum(1 for n in order if "Disabled" in results[n])
summary = f"{passed} of {len(order) - disabled} fault tests passed ({disabled} disabled)\n"
if out_path == "-":
    sys.stdout.write(text)
else:
    with open(out_path, "w", encoding="utf-8") as f:
        f.write(text)
sys.stderr.write(summary)
EOF
exit $rc
