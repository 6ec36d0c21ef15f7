#!/usr/bin/env bash
# The compiler's proof that the batched normals are vectorised: compiles kernels/src/random_batch.cpp
# as the build does (with -fopt-info-vec-optimized) and checks that GCC reports every loop marked
# "vectorised: tests/kernels/check_vectorised.sh" as vectorised with 64-byte (the AVX-512 clone) and
# 32-byte vectors (the AVX2 clone); the x86-64 baseline clone may stay scalar where the cost model
# says so (its 16-byte report is printed when there is one). Other compilers: skipped (exit 77).
#   check_vectorised.sh CXX SOURCE_DIR
set -euo pipefail
cxx="$1" src="$2"
file="$src/kernels/src/random_batch.cpp"
if ! "$cxx" --version 2>/dev/null | grep -qi 'gcc\|g++\|free software foundation'; then
  echo "check_vectorised: $cxx is not GCC; its report differs, skipped"
  exit 77
fi
report=$("$cxx" -std=c++20 -O3 -DNDEBUG -ffp-contract=off -fno-math-errno -I"$src/kernels/include" \
  -fopt-info-vec-optimized -c "$file" -o /dev/null 2>&1)
lines=$(grep -n 'vectorised: tests/kernels/check_vectorised.sh' "$file" | cut -d: -f1)
[ -n "$lines" ] || { echo "check_vectorised: no marked loop in $file"; exit 1; }
status=0
for l in $lines; do
  widths=$(grep "random_batch.cpp:$l:[0-9]*: optimized: loop vectorized" <<<"$report" | grep -o 'using [0-9]* byte' | grep -o '[0-9]*' | sort -un | tr '\n' ' ' || true)
  if grep -qw 64 <<<"$widths" && grep -qw 32 <<<"$widths"; then
    echo "check_vectorised: the loop at random_batch.cpp:$l is vectorised with $widths-byte vectors"
  else
    echo "check_vectorised: FAILED: the loop at random_batch.cpp:$l is vectorised with [${widths}] bytes, not 64 and 32"
    status=1
  fi
done
exit "$status"
