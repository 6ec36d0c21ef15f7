#!/usr/bin/env bash
# End-to-end check of `interplay scale` on a tiny grid (K <= 4, N <= 200, S = 2): exit code, the
# table on stdout, well-formed JSON and CSV, the progress bar on stderr, and the plot (a PNG when
# /usr/bin/python3 has matplotlib, else a warning and still exit 0). Usage: test_scale_cli.sh PATH_TO_INTERPLAY
set -u
bin="$1"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failures=0
check() {  # check NAME COMMAND...
  local name="$1"; shift
  if ! "$@"; then echo "FAIL: $name"; failures=$((failures + 1)); fi
}

"$bin" scale --agents 1,4 --particles 50,200 --threads 1,2 --steps 2 --predictions 1 --horizon 2 \
  --json "$tmp/s.json" --csv "$tmp/s.csv" --plot "$tmp/s.png" > "$tmp/out.txt" 2> "$tmp/err.txt"
check "scale exits 0" test $? -eq 0
check "table on stdout" grep -q '| 4 | 200 | 2 |' "$tmp/out.txt"
check "progress on stderr" grep -q 'done' "$tmp/err.txt"
check "json parses with 8 results" /usr/bin/python3 -c "
import json, sys
d = json.load(open('$tmp/s.json'))
assert len(d['results']) == 8, len(d['results'])
assert all('filter_ms_median' in r for r in d['results'])
"
check "csv has a header and 8 rows" test "$(wc -l < "$tmp/s.csv")" -eq 9
if /usr/bin/python3 -c 'import matplotlib' > /dev/null 2>&1; then
  check "plot is a PNG" test "$(head -c 8 "$tmp/s.png" | od -An -tx1 | tr -d ' \n')" = "89504e470d0a1a0a"
else
  check "plot skipped with a warning" grep -q 'plot skipped' "$tmp/err.txt"
fi

"$bin" scale --agents 0 > /dev/null 2> "$tmp/bad.txt"
check "agents 0 exits 1" test $? -eq 1
check "one-line error" test "$(wc -l < "$tmp/bad.txt")" -eq 1

if [ "$failures" -gt 0 ]; then exit 1; fi
echo "scale cli: all checks passed"
