#!/usr/bin/env bash
# Builds the libFuzzer targets (fuzz/, INTERPLAY_FUZZ=ON) with Clang, AddressSanitizer and
# UndefinedBehaviorSanitizer into build-fuzz/, builds the seed corpora (tools/fuzz_corpus.sh), and
# runs every target for SECONDS (default 600) one after the other, single process, under nice 19.
#   tools/fuzz.sh [SECONDS] [TARGET...]     e.g. tools/fuzz.sh 60 fuzz_config
# A crash, hang (> FUZZ_TIMEOUT s per input, default 10), leak or > 2 GB input leaves its input in
# build-fuzz/artifacts/TARGET/ and fails the run; the summary names each target's executions.
# Under ASan the largest seed maps take up to 3 s on an idle core; at nice 19 on a loaded machine
# they can pass 10 s, which libFuzzer reports as a timeout: raise FUZZ_TIMEOUT there, or set
# FUZZ_NICE=0 (default 19).
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-600}"
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(fuzz_osm_map fuzz_json_map fuzz_track_csv fuzz_config fuzz_c_api)
flags="-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer"
generator=()
command -v ninja >/dev/null 2>&1 && generator=(-G Ninja)
if [ ! -f build-fuzz/CMakeCache.txt ]; then
  CC=clang CXX=clang++ cmake -S . -B build-fuzz "${generator[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" \
    -DCMAKE_C_FLAGS="$flags" -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="$flags" \
    -DCMAKE_SHARED_LINKER_FLAGS="$flags" -DINTERPLAY_FUZZ=ON -DINTERPLAY_WERROR=ON \
    -DINTERPLAY_BUILD_TESTS=OFF -DINTERPLAY_BUILD_BENCH=OFF -DINTERPLAY_BUILD_PYTHON=OFF
fi
nice -n 10 cmake --build build-fuzz -j "${JOBS:-2}" --target "${targets[@]}"
bash tools/fuzz_corpus.sh build-fuzz/corpus
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
status=0
summary=()
for t in "${targets[@]}"; do
  mkdir -p "build-fuzz/artifacts/$t" "build-fuzz/work/$t"
  log="build-fuzz/artifacts/$t.log"
  echo "fuzz: $t for $seconds s (log $log)"
  # New inputs go to work/ (the seed folder is rebuilt on every run); both are read at start.
  if nice -n "${FUZZ_NICE:-19}" "build-fuzz/bin/$t" -max_total_time="$seconds" -timeout="${FUZZ_TIMEOUT:-10}" -rss_limit_mb=2048 -max_len=262144 \
       -print_final_stats=1 -artifact_prefix="build-fuzz/artifacts/$t/" "build-fuzz/work/$t" "build-fuzz/corpus/$t" \
       > "$log" 2>&1; then
    result="no crash"
  else
    result="FAILED: $(ls "build-fuzz/artifacts/$t" | head -3 | tr '\n' ' ')"
    status=1
  fi
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo "?")
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 || true)
  summary+=("$t: ${seconds} s, $runs executions, $cov, $result")
done
printf 'fuzz: %s\n' "${summary[@]}"
exit "$status"
