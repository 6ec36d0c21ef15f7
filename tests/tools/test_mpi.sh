#!/usr/bin/env bash
# `interplay eval|fit|scale` under mpirun against one process (docs/cluster.md): the same JSON but
# for the runtime figures, on shared recordings; a planted bad file on one rank.
# Usage: test_mpi.sh PATH_TO_INTERPLAY MPIRUN eval|fit|scale. Exits 77 (skipped) without mpirun or,
# for eval and fit, without the shared data.
set -u
bin="$1"
mpirun="$2"
what="$3"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failures=0
passes=0
check() {  # check NAME CONDITION...
  local name="$1"; shift
  if "$@"; then passes=$((passes + 1)); else echo "FAIL: $name"; failures=$((failures + 1)); fi
}
if ! command -v "$mpirun" > /dev/null 2>&1; then
  echo "mpi: skipped: no $mpirun"
  exit 77
fi
shared="${INTERPLAY_SHARED_DATA:-$(dirname "$0")/../../../shared/data}/interaction"
[ -d "$shared" ] && shared=$(cd "$shared" && pwd)  # absolute: the bad-file test links to it
run() {  # run NP ARGS...: the program on NP ranks (0: without mpirun)
  local np="$1"; shift
  if [ "$np" -eq 0 ]; then "$bin" "$@"; else "$mpirun" --allow-run-as-root --oversubscribe -np "$np" "$bin" "$@"; fi
}
# same A.json B.json: equal but for the runtime figures (and, for scale, the timings).
same() {
  /usr/bin/python3 - "$1" "$2" "$what" <<'PY'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
if sys.argv[3] == "eval":
    for j in (a, b):
        j.pop("runtime", None)
elif sys.argv[3] == "scale":
    timed = ("ms_", "updates_per_s", "speedup", "wall_s", "fits_budget", "hardware_threads")
    def strip(x):
        if isinstance(x, dict):
            return {k: strip(v) for k, v in x.items() if not any(t in k for t in timed)}
        if isinstance(x, list):
            return [strip(v) for v in x]
        return x
    a, b = strip(a), strip(b)
if a != b:
    keys = sorted(k for k in set(a) | set(b) if a.get(k) != b.get(k))
    print("differ in:", keys)
    sys.exit(1)
PY
}
ranks_of() { /usr/bin/python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["runtime"].get("ranks", 0))' "$1"; }

case "$what" in
eval)
  if [ ! -d "$shared/tracks/DR_USA_Intersection_EP0" ]; then
    echo "mpi: eval skipped: no shared data at $shared"
    exit 77
  fi
  args=(eval --dataset "$shared" --scenario TestScenarioForScripts DR_USA_Intersection_EP0:000,001 --duration 6
        --particles 150 --threads 1 --models interactive,lane-cv,cv --breakdown)
  run 0 "${args[@]}" "$tmp/rows1.csv" --json "$tmp/one.json" --no-progress > "$tmp/one.txt" 2> "$tmp/one.err"
  check "one process exits 0" test $? -eq 0
  for np in 2 3; do
    run "$np" "${args[@]}" "$tmp/rows$np.csv" --json "$tmp/np$np.json" > "$tmp/np$np.txt" 2> "$tmp/np$np.err"
    check "-np $np exits 0" test $? -eq 0
    check "-np $np: the same metrics as one process" same "$tmp/one.json" "$tmp/np$np.json"
    check "-np $np: the same breakdown rows" cmp -s "$tmp/rows1.csv" "$tmp/rows$np.csv"
    check "-np $np: runtime has ranks $np" test "$(ranks_of "$tmp/np$np.json")" = "$np"
    check "-np $np: one report" test "$(grep -c '^interplay eval:' "$tmp/np$np.txt")" -eq 1
    check "-np $np: one progress bar, on rank 0" test "$(tr '\r' '\n' < "$tmp/np$np.err" | grep -c "100.0%.*$np ranks")" -eq 1
  done
  check "one process: no ranks in the runtime" test "$(ranks_of "$tmp/one.json")" = "0"
  # A bad file: the smallest, so the assignment (longest first) gives it to rank 1.
  mkdir -p "$tmp/ds/maps" "$tmp/ds/tracks/T"
  ln -s "$shared/maps/lanelet2_written/TestScenarioForScripts.osm" "$tmp/ds/maps/T.osm"
  ln -s "$shared/tracks/TestScenarioForScripts/vehicle_tracks_000.csv" "$tmp/ds/tracks/T/vehicle_tracks_000.csv"
  { head -1 "$shared/tracks/TestScenarioForScripts/vehicle_tracks_000.csv"; echo "1,1,100,car,1.0"; } > "$tmp/ds/tracks/T/vehicle_tracks_001.csv"
  run 2 eval --dataset "$tmp/ds" --duration 6 --particles 100 --threads 1 --json "$tmp/bad.json" --no-progress \
      > "$tmp/bad.txt" 2> "$tmp/bad.err"
  check "bad file: exit status non-zero" test $? -ne 0
  check "bad file: the error names file, line and rank" grep -q "vehicle_tracks_001.csv:2: .*(rank 1)" "$tmp/bad.err"
  check "bad file: the report lists it" grep -q "FAILED .*vehicle_tracks_001.csv" "$tmp/bad.txt"
  check "bad file: the report says it is incomplete" grep -q "INCOMPLETE: 1 file" "$tmp/bad.txt"
  check "bad file: the other file was evaluated" grep -q "^ML-FDE\|samples" "$tmp/bad.txt"
  check "bad file: no JSON that looks complete" test ! -e "$tmp/bad.json"
  ;;
fit)
  if [ ! -d "$shared/tracks/DR_USA_Intersection_EP0" ]; then
    echo "mpi: fit skipped: no shared data at $shared"
    exit 77
  fi
  args=(fit --dataset "$shared" --scenario TestScenarioForScripts DR_USA_Intersection_EP0:000 --max-evaluations 40 --likelihood-powers 1,0.1
        --filter-duration 4 --threads 1 --no-progress)
  run 0 "${args[@]}" --out "$tmp/one.json" --report "$tmp/one.report.json" > "$tmp/one.txt" 2> "$tmp/one.err"
  check "one process exits 0" test $? -eq 0
  for np in 2 3; do
    run "$np" "${args[@]}" --out "$tmp/np$np.json" --report "$tmp/np$np.report.json" > "$tmp/np$np.txt" 2> "$tmp/np$np.err"
    check "-np $np exits 0" test $? -eq 0
    check "-np $np: the same fitted configuration" cmp -s "$tmp/one.json" "$tmp/np$np.json"
    check "-np $np: the same report" cmp -s "$tmp/one.report.json" "$tmp/np$np.report.json"
    check "-np $np: one report on stdout" test "$(grep -c '^interplay fit:' "$tmp/np$np.txt")" -eq 1
    check "-np $np: says the ranks" grep -q "$np ranks" "$tmp/np$np.txt"
  done
  ;;
scale)
  args=(scale --agents 1,2 --particles 50,100 --threads 1,2 --steps 2 --predictions 1 --horizon 2 --cap-ms 0)
  run 0 "${args[@]}" --json "$tmp/one.json" --csv "$tmp/one.csv" --no-progress > "$tmp/one.txt" 2> "$tmp/one.err"
  check "one process exits 0" test $? -eq 0
  # The CSV's columns that are not timings: K, N, threads, skipped, ESS, combinations, pruned, related.
  untimed() { cut -d, -f1-4,10-14 "$1"; }
  for np in 2 3; do
    run "$np" "${args[@]}" --json "$tmp/np$np.json" --csv "$tmp/np$np.csv" > "$tmp/np$np.txt" 2> "$tmp/np$np.err"
    check "-np $np exits 0" test $? -eq 0
    check "-np $np: the same JSON but for the timings" same "$tmp/one.json" "$tmp/np$np.json"
    check "-np $np: the same CSV but for the timings" test "$(untimed "$tmp/one.csv")" = "$(untimed "$tmp/np$np.csv")"
    check "-np $np: one table" test "$(grep -c '^| K' "$tmp/np$np.txt")" -eq "$(grep -c '^| K' "$tmp/one.txt")"
    check "-np $np: one progress bar, on rank 0" test "$(tr '\r' '\n' < "$tmp/np$np.err" | grep -c ' done')" -eq 1
  done
  run 2 scale --agents 1 --particles 50 --threads 1 --steps 1 --cap-ms 100 > /dev/null 2> "$tmp/cap.err"
  check "-np 2 with a cap: refused" test $? -ne 0
  check "-np 2 with a cap: says why" grep -q "cap-ms" "$tmp/cap.err"
  ;;
*)
  echo "usage: test_mpi.sh PATH_TO_INTERPLAY MPIRUN eval|fit|scale" >&2
  exit 2
  ;;
esac
echo "mpi $what: $passes passed, $failures failed"
[ "$failures" -eq 0 ]
