#!/usr/bin/env bash
# End-to-end checks of `interplay view` and `interplay eval --view`: options, one-line errors, no
# silent overwrite, and a page that is one self-contained file. The page in a browser:
# test_view_browser.py. Usage: test_view_cli.sh PATH_TO_INTERPLAY
set -u
bin="$1"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failures=0
passes=0
check() {  # check NAME CONDITION...
  local name="$1"; shift
  if "$@"; then passes=$((passes + 1)); else echo "FAIL: $name"; failures=$((failures + 1)); fi
}
one_line() { test "$(wc -l < "$1")" -eq 1; }

# A synthetic scene on the built-in 4-way intersection (tests/tools/synthetic_scene.sh).
. "$(dirname "$0")/synthetic_scene.sh"
write_synthetic_scene "$tmp/scene.csv"

"$bin" --help > "$tmp/help.txt"
check "help lists view" grep -q "view" "$tmp/help.txt"
"$bin" view --help > "$tmp/help.txt"
for opt in --map --tracks --out --models --from --to --horizon --every --force; do
  check "view help lists $opt" grep -q -- "$opt" "$tmp/help.txt"
done

"$bin" view --map builtin:intersection4 --tracks "$tmp/scene.csv" --out "$tmp/page.html" > "$tmp/out.txt" 2> "$tmp/err.txt"
check "view exits 0" test $? -eq 0
check "view says what it wrote" grep -q "wrote $tmp/page.html" "$tmp/out.txt"
check "view progress bar on stderr" grep -q "frames/s" "$tmp/err.txt"
check "page written" test -s "$tmp/page.html"
check "page is HTML" grep -q "<!DOCTYPE html>" "$tmp/page.html"
check "page holds its data" grep -q '"format":"interplay-view"' "$tmp/page.html"
check "page names the map" grep -q '"name":"builtin:intersection4"' "$tmp/page.html"
check "page holds both vehicles" test "$(grep -o '"type":"car"' "$tmp/page.html" | wc -l)" -eq 2
# Self-contained: no external script, style, image or frame; nothing fetched.
check "page loads no file" bash -c "! grep -Eiq '<(script|img|iframe|link)[^>]* (src|href)=' '$tmp/page.html'"
check "page imports no style" bash -c "! grep -Eq '@import|url\\((https?:|//)' '$tmp/page.html'"
check "page fetches nothing" bash -c "! grep -Eq 'fetch\\(|XMLHttpRequest|WebSocket|EventSource|import\\(' '$tmp/page.html'"
check "page has two script elements" test "$(grep -o '<script' "$tmp/page.html" | wc -l)" -eq 2

# No silent overwrite.
echo keep > "$tmp/keep.html"
"$bin" view --map builtin:intersection4 --tracks "$tmp/scene.csv" --out "$tmp/keep.html" > /dev/null 2> "$tmp/err.txt"
check "existing page refused" test $? -ne 0
check "existing page error is one line" one_line "$tmp/err.txt"
check "existing page kept" grep -qx keep "$tmp/keep.html"
"$bin" view --map builtin:intersection4 --tracks "$tmp/scene.csv" --out "$tmp/keep.html" --force --no-progress \
    --models ctrv --every 0.2 --horizon 2 --from 1 --to 6 > /dev/null 2> "$tmp/err.txt"
check "existing page replaced with --force" grep -q "interplay-view" "$tmp/keep.html"
check "no progress bar with --no-progress" test ! -s "$tmp/err.txt"
check "--models ctrv: one model on the page" test "$(grep -o '"scene_model"' "$tmp/keep.html" | wc -l)" -eq 1
check "--from/--to: the page starts at 1 s" grep -q '"t_first_ms":1000' "$tmp/keep.html"
check "--horizon 2: errors at 1 and 2 s" grep -q '"error_horizons_s":\[1.0,2.0\]' "$tmp/keep.html"

# Bad input: one line naming the problem, as eval.
expect_error() {  # expect_error NAME PATTERN ARGS...
  local name="$1" pattern="$2"; shift 2
  "$bin" view "$@" > /dev/null 2> "$tmp/err.txt"
  local rc=$?
  check "$name exits non-zero" test $rc -ne 0
  check "$name error is one line" one_line "$tmp/err.txt"
  check "$name error says '$pattern'" grep -q -- "$pattern" "$tmp/err.txt"
}
expect_error "view without input" "needs --map, --tracks and --out"
expect_error "missing map" "missing.osm" --map "$tmp/missing.osm" --tracks "$tmp/scene.csv" --out "$tmp/x.html"
printf 'track_id,frame_id,timestamp_ms,agent_type,x,y,vx,vy,psi_rad,length,width\n1,1,100,car,1,2\n' > "$tmp/short.csv"
expect_error "broken track file" "short.csv:2: 6 fields" --map builtin:intersection4 --tracks "$tmp/short.csv" --out "$tmp/x.html"
expect_error "missing track file" "nope.csv" --map builtin:intersection4 --tracks "$tmp/nope.csv" --out "$tmp/x.html"
expect_error "horizon off the step" "--horizon 0.3" --map builtin:intersection4 --tracks "$tmp/scene.csv" --out "$tmp/x.html" --horizon 0.3
expect_error "period off the step" "--every 0.5" --map builtin:intersection4 --tracks "$tmp/scene.csv" --out "$tmp/x.html" --every 0.5
expect_error "from after to" "is not before --to" --map builtin:intersection4 --tracks "$tmp/scene.csv" --out "$tmp/x.html" --from 5 --to 2
expect_error "window without vehicles" "no vehicle is recorded between" --map builtin:intersection4 --tracks "$tmp/scene.csv" --out "$tmp/x.html" --from 100
expect_error "unknown model" "unknown model 'bogus'" --map builtin:intersection4 --tracks "$tmp/scene.csv" --out "$tmp/x.html" --models interactive,bogus
check "no page after errors" test ! -e "$tmp/x.html"

# eval --view: one page per track file, not overwritten unasked.
cp "$tmp/scene.csv" "$tmp/a.csv"
cp "$tmp/scene.csv" "$tmp/b.csv"
"$bin" eval --map builtin:intersection4 --tracks "$tmp/a.csv" "$tmp/b.csv" --models interactive,cv --particles 200 \
    --view "$tmp/pages" --no-progress > "$tmp/out.txt" 2> "$tmp/err.txt"
check "eval --view exits 0" test $? -eq 0
check "eval --view writes a.html" grep -q "interplay-view" "$tmp/pages/a.html"
check "eval --view writes b.html" grep -q "interplay-view" "$tmp/pages/b.html"
check "eval --view pages have eval's horizons" grep -q '"error_horizons_s":\[1.0,2.0,3.0,5.0\]' "$tmp/pages/a.html"
check "eval --view says what it wrote" grep -q "wrote $tmp/pages/b.html" "$tmp/out.txt"
check "eval still prints its table" grep -q "Interacting subset" "$tmp/out.txt"
"$bin" eval --map builtin:intersection4 --tracks "$tmp/a.csv" --models cv --view "$tmp/pages" > /dev/null 2> "$tmp/err.txt"
check "eval --view does not overwrite unasked" test $? -ne 0
check "eval --view names the page" grep -q "pages/a.html: exists" "$tmp/err.txt"
mkdir -p "$tmp/other"
cp "$tmp/scene.csv" "$tmp/other/a.csv"
"$bin" eval --map builtin:intersection4 --tracks "$tmp/a.csv" "$tmp/other/a.csv" --models cv --view "$tmp/pages2" > /dev/null 2> "$tmp/err.txt"
check "eval --view refuses two files of one name" grep -q "would both write" "$tmp/err.txt"

echo "cli.view: $passes passed, $failures failed"
test "$failures" -eq 0
