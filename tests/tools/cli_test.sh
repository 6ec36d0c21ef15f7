#!/usr/bin/env bash
# End-to-end checks of the `interplay map` command: exit codes, one-line errors, JSON keys, SVG,
# and that an existing output file is not overwritten unasked. Usage: cli_test.sh PATH_TO_INTERPLAY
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

# The default map, as JSON: the documented keys are there.
"$bin" map --json > "$tmp/out.json" 2> "$tmp/err.txt"
check "builtin map exits 0" test $? -eq 0
for key in '"lanes"' '"conflicts"' '"entry_lanes"' '"routes"' '"warnings"' '"errors"'; do
  check "json has $key" grep -q "$key" "$tmp/out.json"
done
check "json lanes of intersection4" grep -q '"lanes": 20' "$tmp/out.json"

# Every built-in map loads.
for name in intersection4 tjunction roundabout; do
  "$bin" map --map "builtin:$name" > "$tmp/$name.txt"
  check "builtin:$name exits 0" test $? -eq 0
  check "builtin:$name has no warnings" grep -q "warnings         0" "$tmp/$name.txt"
done

# Unreadable file: non-zero exit and a single line naming the file.
"$bin" map --map "$tmp/missing.osm" > "$tmp/out.txt" 2> "$tmp/err.txt"
check "missing file exits non-zero" test $? -ne 0
check "missing file error is one line" test "$(wc -l < "$tmp/err.txt")" -eq 1
check "missing file error names the file" grep -q "missing.osm" "$tmp/err.txt"

# Not OSM at all.
printf 'this is not xml\n' > "$tmp/garbage.osm"
"$bin" map --map "$tmp/garbage.osm" > /dev/null 2> "$tmp/err.txt"
check "garbage file exits non-zero" test $? -ne 0
check "garbage error is one line" test "$(wc -l < "$tmp/err.txt")" -eq 1
printf '<?xml version="1.0"?>\n<html><body/></html>\n' > "$tmp/page.osm"
"$bin" map --map "$tmp/page.osm" > /dev/null 2> "$tmp/err.txt"
check "non-OSM XML exits non-zero" test $? -ne 0
check "non-OSM XML error names the file" grep -q "page.osm" "$tmp/err.txt"

# Unknown map kind and bad origin.
"$bin" map --map "$tmp/map.txt" > /dev/null 2> "$tmp/err.txt"
check "unknown map kind exits non-zero" test $? -ne 0
"$bin" map --origin 91,0 > /dev/null 2> "$tmp/err.txt"
check "bad origin exits non-zero" test $? -ne 0
check "bad origin names the option" grep -q -- "--origin" "$tmp/err.txt"

# SVG output, and no silent overwrite.
"$bin" map --svg "$tmp/map.svg" > /dev/null
check "svg written" grep -q "</svg>" "$tmp/map.svg"
echo keep > "$tmp/keep.svg"
"$bin" map --svg "$tmp/keep.svg" > /dev/null 2> "$tmp/err.txt"
check "existing svg refused" test $? -ne 0
check "existing svg kept" grep -qx keep "$tmp/keep.svg"
"$bin" map --svg "$tmp/keep.svg" --force > /dev/null
check "existing svg replaced with --force" grep -q "</svg>" "$tmp/keep.svg"

# Help names the subcommand.
"$bin" --help > "$tmp/help.txt"
check "help lists map" grep -q "map" "$tmp/help.txt"
"$bin" map --help > "$tmp/help.txt"
check "map help lists --svg" grep -q -- "--svg" "$tmp/help.txt"

# eval: argument and input errors are one line naming the problem.
"$bin" eval --help > "$tmp/help.txt"
check "eval help lists --dataset" grep -q -- "--dataset" "$tmp/help.txt"
"$bin" eval > /dev/null 2> "$tmp/err.txt"
check "eval without input exits non-zero" test $? -ne 0
check "eval without input says what it needs" grep -q "needs --map and --tracks" "$tmp/err.txt"
printf 'track_id,frame_id,timestamp_ms,agent_type,x,y,vx,vy,psi_rad,length,width\n1,1,100,car,1,2\n' > "$tmp/short.csv"
"$bin" eval --map builtin:intersection4 --tracks "$tmp/short.csv" > /dev/null 2> "$tmp/err.txt"
check "eval of a broken track file exits non-zero" test $? -ne 0
check "eval error names file and line" grep -q "short.csv:2: 6 fields" "$tmp/err.txt"
check "eval error is one line" test "$(wc -l < "$tmp/err.txt")" -eq 1

# eval --breakdown on a synthetic scene (tests/tools/synthetic_scene.sh): one row per sample and model.
. "$(dirname "$0")/synthetic_scene.sh"
write_synthetic_scene "$tmp/scene.csv"
check "eval help lists --breakdown" grep -q -- "--breakdown" "$tmp/help.txt"
"$bin" eval --map builtin:intersection4 --tracks "$tmp/scene.csv" --models interactive,cv --particles 100 \
    --breakdown "$tmp/rows.csv" --json "$tmp/bd.json" --no-progress > "$tmp/out.txt" 2> "$tmp/err.txt"
check "eval --breakdown exits 0" test $? -eq 0
check "eval --breakdown header" grep -q "^file,model,track_id,t0_s,speed_mps,accel_mps2,speed_band," "$tmp/rows.csv"
samples=$(grep -o '^  "samples": [0-9]*' "$tmp/bd.json" | grep -o '[0-9]*$')
check "eval --breakdown has two rows per sample" test "$(($(wc -l < "$tmp/rows.csv") - 1))" -eq "$((2 * samples))"
check "eval --breakdown says what it wrote" grep -q "wrote $tmp/rows.csv" "$tmp/out.txt"
check "eval json has the breakdown summary" grep -q '"speed_band"' "$tmp/bd.json"
check "eval prints the calibration line" grep -q "Route calibration (interactive" "$tmp/out.txt"
"$bin" eval --map builtin:intersection4 --tracks "$tmp/scene.csv" --models cv --breakdown "$tmp/rows.csv" \
    --no-progress > /dev/null 2> "$tmp/err.txt"
check "eval does not overwrite its breakdown unasked" test $? -ne 0
check "eval breakdown refusal names the file" grep -q "rows.csv: exists" "$tmp/err.txt"
"$bin" eval --map builtin:intersection4 --tracks "$tmp/scene.csv" --models cv --breakdown "$tmp/rows.csv" \
    --force --no-progress > /dev/null 2> "$tmp/err.txt"
check "eval --force replaces the breakdown" test "$(cut -d, -f2 "$tmp/rows.csv" | sort -u | tr '\n' ' ')" = "cv model "

# eval end to end on the shared TestScenarioForScripts sample, in dataset mode (skipped without it).
shared="${INTERPLAY_SHARED_DATA:-$(dirname "$0")/../../../shared/data}/interaction"
if [ -d "$shared/tracks/TestScenarioForScripts" ]; then
  "$bin" eval --dataset "$shared" --scenario TestScenarioForScripts --json "$tmp/eval.json" \
      --predictions "$tmp/pred.csv" --particles 200 > "$tmp/eval.txt" 2> "$tmp/err.txt"
  check "eval dataset mode exits 0" test $? -eq 0
  check "eval prints the interacting table" grep -q "Interacting subset" "$tmp/eval.txt"
  check "eval progress bar on stderr" grep -q "frames/s" "$tmp/err.txt"
  for key in '"models"' '"runtime"' '"samples"' '"route_unmatched"' '"ms_per_step_p99"' '"min_ade6"'; do
    check "eval json has $key" grep -q "$key" "$tmp/eval.json"
  done
  check "eval predictions csv header" grep -q "^case_id,track_id,frame_id,timestamp_ms,x1,y1" "$tmp/pred.csv"
  "$bin" eval --dataset "$shared" --scenario TestScenarioForScripts --json "$tmp/eval.json" > /dev/null 2> "$tmp/err.txt"
  check "eval does not overwrite its json unasked" test $? -ne 0
  "$bin" eval --dataset "$shared" --scenario NoSuchScenario > /dev/null 2> "$tmp/err.txt"
  check "eval unknown scenario names the map" grep -q "NoSuchScenario.osm" "$tmp/err.txt"
else
  echo "cli: eval end-to-end checks skipped: no shared data at $shared"
fi

# fit on the synthetic scene: writes a configuration eval accepts, never overwrites unasked, clear errors.
"$bin" fit --map builtin:intersection4 --tracks "$tmp/scene.csv" --no-tempering --max-evaluations 30 --no-progress \
  --out "$tmp/fitted.json" --report "$tmp/fit_report.json" > "$tmp/fit.txt" 2> "$tmp/err.txt"
check "fit exits 0" test $? -eq 0
check "fit wrote a configuration" grep -q '"desired_speed_factor"' "$tmp/fitted.json"
check "fit report has the stages" grep -q '"lane keeping"' "$tmp/fit_report.json"
"$bin" eval --map builtin:intersection4 --tracks "$tmp/scene.csv" --models interactive --particles 100 \
  --config "$tmp/fitted.json" --no-progress > /dev/null 2> "$tmp/err.txt"
check "eval accepts the fitted configuration" test $? -eq 0
cp "$tmp/fitted.json" "$tmp/fitted.before"
"$bin" fit --map builtin:intersection4 --tracks "$tmp/scene.csv" --no-tempering --max-evaluations 30 --no-progress \
  --out "$tmp/fitted.json" > /dev/null 2> "$tmp/err.txt"
check "fit refuses an existing --out" test $? -ne 0
check "fit names the existing file" grep -q "fitted.json" "$tmp/err.txt"
check "fit kept the existing file" cmp -s "$tmp/fitted.json" "$tmp/fitted.before"
"$bin" fit --tracks "$tmp/scene.csv" --map builtin:intersection4 --out "$tmp/x.json" > /dev/null 2> "$tmp/err.txt"
check "fit: --tracks before --map is an error" grep -q "before any --map" "$tmp/err.txt"
"$bin" fit --map builtin:intersection4 --tracks "$tmp/missing.csv" --out "$tmp/y.json" > /dev/null 2> "$tmp/err.txt"
check "fit: a missing track file is named" grep -q "missing.csv" "$tmp/err.txt"
"$bin" fit --map builtin:intersection4 --tracks "$tmp/scene.csv" --no-tempering --max-evaluations 30 --no-progress \
  --replay-grid /action/idm_time_headway_s=2 --filter-duration 10 --out "$tmp/grid.json" --report "$tmp/grid_report.json" \
  > "$tmp/fit.txt" 2> "$tmp/err.txt"
check "fit --replay-grid exits 0" test $? -eq 0
check "fit --replay-grid reports its replays" grep -q '"key": "/action/idm_time_headway_s"' "$tmp/grid_report.json"
check "fit --replay-grid prints its table" grep -q "replay grid /action/idm_time_headway_s" "$tmp/fit.txt"
"$bin" fit --map builtin:intersection4 --tracks "$tmp/scene.csv" --replay-grid /action/no_such=1 --out "$tmp/z.json" \
  > /dev/null 2> "$tmp/err.txt"
check "fit: a --replay-grid key that is none is named" grep -q "/action/no_such" "$tmp/err.txt"
check "fit: a bad --replay-grid writes nothing" test ! -e "$tmp/z.json"
"$bin" fit --map builtin:intersection4 --tracks "$tmp/scene.csv" --replay-grid /action/idm_time_headway_s=1,x \
  --out "$tmp/z.json" > /dev/null 2> "$tmp/err.txt"
check "fit: a --replay-grid value that is no number is named" grep -q "'x' is not a number" "$tmp/err.txt"

echo "cli: $passes passed, $failures failed"
test "$failures" -eq 0
