#!/usr/bin/env bash
# Nothing the user has is overwritten unasked: for every command that writes files (map, eval,
# reproduce, demo, view, scale), an existing output file survives a run without --force, the run
# exits non-zero with a one-line error naming the file, and (for scale, whose files are written
# last) --force replaces it. Usage: test_no_overwrite.sh PATH_TO_INTERPLAY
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

# survives NAME FILE COMMAND...: FILE holds "keep"; COMMAND (without --force) must refuse and leave it.
survives() {
  local name="$1" file="$2"; shift 2
  mkdir -p "$(dirname "$file")"
  echo keep > "$file"
  "$@" > "$tmp/out.txt" 2> "$tmp/err.txt"
  check "$name: refused" test $? -ne 0
  check "$name: file kept" grep -qx keep "$file"
  check "$name: error names the file" grep -qF "$file: exists; not overwritten (pass --force to replace it)" "$tmp/err.txt"
  check "$name: error is one line" test "$(wc -l < "$tmp/err.txt")" -eq 1
}

printf 'track_id,frame_id,timestamp_ms,agent_type,x,y,vx,vy,psi_rad,length,width\n' > "$tmp/scene.csv"
for f in $(seq 1 30); do
  awk -v f="$f" 'BEGIN { printf "1,%d,%d,car,1.75,%.3f,0,6,1.5708,4.5,1.8\n", f, f * 100, -50 + 0.6 * f }' >> "$tmp/scene.csv"
done

survives "map --svg" "$tmp/map/keep.svg" "$bin" map --svg "$tmp/map/keep.svg"
for opt in --json --predictions; do
  survives "eval $opt" "$tmp/eval/keep$opt" "$bin" eval --map builtin:intersection4 --tracks "$tmp/scene.csv" \
    --no-progress "$opt" "$tmp/eval/keep$opt"
done
survives "eval --view" "$tmp/evalview/scene.html" "$bin" eval --map builtin:intersection4 --tracks "$tmp/scene.csv" \
  --no-progress --view "$tmp/evalview"
for f in reproduce.json summary.md; do
  survives "reproduce $f" "$tmp/rep/$f" "$bin" reproduce --out "$tmp/rep" --seeds 1 --no-plots
  rm -f "$tmp/rep/$f"
done
for f in reproduce.json scene1_tracks.csv scene1_tracks.json scene1.html; do
  survives "demo $f" "$tmp/demo/$f" "$bin" demo --out "$tmp/demo"
  rm -f "$tmp/demo/$f"
done
survives "view --out" "$tmp/view/keep.html" "$bin" view --map builtin:intersection4 --tracks "$tmp/scene.csv" \
  --out "$tmp/view/keep.html" --no-progress

# scale refuses before the study runs; the plot's JSON (next to the plot without --json) counts too.
scale=("$bin" scale --agents 1 --particles 50 --threads 1 --steps 1 --predictions 1 --horizon 1 --no-progress)
for opt in --json --csv --markdown --plot; do
  survives "scale $opt" "$tmp/scale/keep$opt" "${scale[@]}" "$opt" "$tmp/scale/keep$opt"
done
survives "scale --plot's json" "$tmp/scale/p.png.json" "${scale[@]}" --plot "$tmp/scale/p.png"
check "scale refused before writing anything" test ! -e "$tmp/scale/p.png"
"${scale[@]}" --json "$tmp/scale/keep--json" --csv "$tmp/scale/keep--csv" --markdown "$tmp/scale/keep--markdown" \
  --force > /dev/null 2> "$tmp/err.txt"
check "scale --force exits 0" test $? -eq 0
check "scale --force replaces the json" grep -q '"results"' "$tmp/scale/keep--json"
check "scale --force replaces the csv" test "$(wc -l < "$tmp/scale/keep--csv")" -eq 2
check "scale --force replaces the markdown" grep -q '^|' "$tmp/scale/keep--markdown"

echo "no overwrite: $passes passed, $failures failed"
test "$failures" -eq 0
