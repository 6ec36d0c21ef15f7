#!/usr/bin/env bash
# Installs the current build into a temporary prefix, then configures, builds and runs the
# consumer project against it: run.sh BUILD_DIR CONSUMER_SOURCE_DIR CMAKE.
set -euo pipefail
build=$1
src=$2
cmake=${3:-cmake}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$cmake" --install "$build" --prefix "$tmp/prefix" >"$tmp/install.log"
# Only the lean public headers are installed: nothing that needs Eigen, TBB or the kernels.
ls "$tmp/prefix/include/interplay"
if grep -l -E '#include [<"](Eigen|oneapi|tbb|interplay/kernels)' "$tmp/prefix/include/interplay/"*; then
  echo "an installed header includes a dependency's or an internal header" >&2
  exit 1
fi
"$cmake" -S "$src" -B "$tmp/build" -DCMAKE_PREFIX_PATH="$tmp/prefix" -DCMAKE_BUILD_TYPE=Release >"$tmp/configure.log" ||
  { cat "$tmp/configure.log"; exit 1; }
"$cmake" --build "$tmp/build" -j 2 >"$tmp/build.log" || { cat "$tmp/build.log"; exit 1; }
"$tmp/build/consumer_cpp"
"$tmp/build/consumer_c"
echo "consumer: built and ran against the install in a temporary prefix"
