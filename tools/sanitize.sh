#!/usr/bin/env bash
# Builds interplay with Debian's Clang and a sanitizer, and runs the tests that fit under it.
#   tools/sanitize.sh asan   AddressSanitizer + UndefinedBehaviorSanitizer (build-asan/): the C++
#                            suites, the C ABI test and the command-line tests. Left out: the
#                            Python module (an instrumented extension needs libasan preloaded into
#                            the interpreter), the external consumer project (built without the
#                            sanitizer, it cannot link the instrumented library), the browser test
#                            (Chromium, not our code), the plot scripts (Python only) and the
#                            soak test (minutes under ASan; CI's time: the GCC run has it).
#   tools/sanitize.sh tsan   ThreadSanitizer (build-tsan/): the threaded tests of the Engine
#                            (EngineThreads.*: const queries from four threads on one Engine,
#                            Engines in four threads, changes racing queries). Their Engines use
#                            one arena thread, because Debian's TBB is not instrumented and TSan
#                            cannot see the synchronisation inside it.
# Both build with INTERPLAY_MPI=OFF: OpenMPI's own allocations are reported as leaks under ASan and
# its uninstrumented progress engine is opaque to TSan; the MPI code (engine/cluster/src/cluster_mpi.cpp)
# is covered by the GCC build's mpi tests. Any sanitizer report fails the run. Extra arguments go
# to ctest (asan) or to the test program (tsan). JOBS (default 2) sets the build's parallelism.
set -euo pipefail
cd "$(dirname "$0")/.."
kind="${1:-}"
shift || true
jobs="${JOBS:-2}"
generator=()
command -v ninja >/dev/null 2>&1 && generator=(-G Ninja)

configure() {  # configure DIR FLAGS [C_LIBS]: C_LIBS go on the link line of the C programs only
  local dir="$1" flags="$2" c_libs="${3:-}"
  mkdir -p "$dir"
  CC=clang CXX=clang++ cmake -S . -B "$dir" "${generator[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" \
    -DCMAKE_C_FLAGS="$flags" -DCMAKE_CXX_FLAGS="$flags" \
    -DCMAKE_EXE_LINKER_FLAGS="$flags" -DCMAKE_SHARED_LINKER_FLAGS="$flags" -DCMAKE_MODULE_LINKER_FLAGS="$flags" \
    -DCMAKE_C_STANDARD_LIBRARIES="$c_libs" \
    -DINTERPLAY_WERROR=ON -DINTERPLAY_MPI=OFF -DINTERPLAY_BUILD_BENCH=OFF -DINTERPLAY_BUILD_PYTHON=OFF > "$dir/configure.log" ||
    { cat "$dir/configure.log"; exit 1; }
}

case "$kind" in
  asan)
    # The C ABI test is linked by the C driver, which leaves out UBSan's C++ runtime that the
    # instrumented library needs (vptr checks): name it.
    configure build-asan "-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer" \
      "$(clang -print-runtime-dir)/libclang_rt.ubsan_standalone_cxx-x86_64.a -lstdc++"
    cmake --build build-asan -j "$jobs"
    export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1}"
    export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
    ctest --test-dir build-asan --output-on-failure -j "$jobs" \
      -E '^(python\.pytest|consumer\.find_package|view\.browser|plot\.reproduce|soak\.short)$' "$@"
    ;;
  tsan)
    configure build-tsan "-fsanitize=thread -fno-omit-frame-pointer"
    cmake --build build-tsan -j "$jobs" --target interplay_tests_api
    export TSAN_OPTIONS="${TSAN_OPTIONS:-halt_on_error=1:second_deadlock_stack=1}"
    build-tsan/bin/interplay_tests_api --gtest_filter='EngineThreads.*' "$@"
    ;;
  *)
    echo "usage: tools/sanitize.sh asan|tsan [arguments for ctest (asan) or the test program (tsan)]" >&2
    exit 2
    ;;
esac
