#!/usr/bin/env bash
# Checks of tools/plot_reproduce.py on tests/tools/data/reproduce_sample.json: the PNGs it writes,
# that it does not overwrite them without --force, and its exit codes and one-line errors for bad
# input. Skips (exit 0) when /usr/bin/python3 has no matplotlib.
# Usage: bash tests/tools/test_plot_reproduce.sh
set -u
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(cd "$here/../.." && pwd)
python=/usr/bin/python3
script="$root/tools/plot_reproduce.py"
sample="$here/data/reproduce_sample.json"

if ! "$python" -c 'import matplotlib' > /dev/null 2>&1; then
  echo "SKIP: $python cannot import matplotlib (apt-get install python3-matplotlib)"
  exit 0
fi

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failures=0
passes=0
check() {  # check NAME COMMAND...
  local name="$1"; shift
  if "$@"; then passes=$((passes + 1)); else echo "FAIL: $name"; failures=$((failures + 1)); fi
}
is_png() {  # non-empty and starts with the 8-byte PNG signature
  [ -s "$1" ] && [ "$(head -c 8 "$1" | od -An -tx1 | tr -d ' \n')" = "89504e470d0a1a0a" ]
}
one_line_naming() {  # one_line_naming FILE TEXT: FILE has exactly one line and it contains TEXT
  [ "$(wc -l < "$1")" -eq 1 ] && grep -qF -- "$2" "$1"
}
fingerprint() {  # content hashes and modification times of the PNGs in a directory
  (cd "$1" && sha256sum ./*.png && stat -c '%n %Y.%y' ./*.png)
}

out="$tmp/plots"
expected="scene1_routes.png scene1_error.png scene2_routes.png scene2_error.png"

# First run: every expected PNG is written, is a PNG, and its path is printed.
"$python" "$script" "$sample" --out "$out" > "$tmp/stdout.txt" 2> "$tmp/stderr.txt"
check "first run exits 0" test $? -eq 0
check "first run prints nothing on stderr" test ! -s "$tmp/stderr.txt"
for f in $expected; do
  check "$f is a non-empty PNG" is_png "$out/$f"
  check "$f path printed" grep -qxF "$out/$f" "$tmp/stdout.txt"
done
check "one path per line, nothing else" test "$(wc -l < "$tmp/stdout.txt")" -eq 4
check "only the expected files" test "$(ls "$out" | wc -l)" -eq 4

# Second run without --force: exit 2, one line naming an existing PNG, files untouched.
fingerprint "$out" > "$tmp/before.txt"
sleep 1  # so that a rewrite would show in the modification times too
"$python" "$script" "$sample" --out "$out" > "$tmp/stdout2.txt" 2> "$tmp/stderr2.txt"
check "second run without --force exits 2" test $? -eq 2
check "second run names an existing PNG" grep -qE "$out/scene[12]_(routes|error)\.png" "$tmp/stderr2.txt"
check "second run error is one line" test "$(wc -l < "$tmp/stderr2.txt")" -eq 1
check "second run writes nothing to stdout" test ! -s "$tmp/stdout2.txt"
fingerprint "$out" > "$tmp/after.txt"
check "second run leaves the PNGs untouched" cmp -s "$tmp/before.txt" "$tmp/after.txt"

# With --force the PNGs are rewritten.
"$python" "$script" "$sample" --out "$out" --force > "$tmp/stdout3.txt" 2> "$tmp/stderr3.txt"
check "--force run exits 0" test $? -eq 0
check "--force run prints the four paths" test "$(wc -l < "$tmp/stdout3.txt")" -eq 4
for f in $expected; do
  check "$f still a PNG after --force" is_png "$out/$f"
done

# Missing file: exit 2, one line naming it, nothing written.
"$python" "$script" "$tmp/missing.json" --out "$tmp/none" > /dev/null 2> "$tmp/err_missing.txt"
check "missing file exits 2" test $? -eq 2
check "missing file error names the file" one_line_naming "$tmp/err_missing.txt" "$tmp/missing.json"
check "missing file writes no output directory" test ! -e "$tmp/none"

# Invalid JSON: exit 2, one line naming it.
printf '{"scenes": {"scene1": ' > "$tmp/bad.json"
"$python" "$script" "$tmp/bad.json" --out "$tmp/none" > /dev/null 2> "$tmp/err_bad.txt"
check "invalid JSON exits 2" test $? -eq 2
check "invalid JSON error names the file" one_line_naming "$tmp/err_bad.txt" "$tmp/bad.json"

# Valid JSON without "scenes": exit 2, one line naming it.
printf '{"seeds": 3}\n' > "$tmp/noscenes.json"
"$python" "$script" "$tmp/noscenes.json" --out "$tmp/none" > /dev/null 2> "$tmp/err_noscenes.txt"
check "JSON without scenes exits 2" test $? -eq 2
check "JSON without scenes error names the file" one_line_naming "$tmp/err_noscenes.txt" "$tmp/noscenes.json"

# --help works.
"$python" "$script" --help > "$tmp/help.txt" 2>&1
check "--help exits 0" test $? -eq 0
check "--help mentions --force" grep -q -- "--force" "$tmp/help.txt"

echo "plot: $passes passed, $failures failed"
[ "$failures" -eq 0 ]
