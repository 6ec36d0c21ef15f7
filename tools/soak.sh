#!/usr/bin/env bash
# The long form of the soak test (docs/reliability.md, "Long runs"): every shared recording whole,
# back to back (one Engine per file), then one hour of a synthetic scene with vehicles entering and
# leaving; prints the RSS after every file and every 10 simulated minutes, and fails on a NaN or on
# RSS growing (over the files: by more than 10 % + 16 MB of the largest after the first half; over
# the hour: by more than 16 MB). ctest's soak.short is the same on 20 s per file and 5 min.
#   tools/soak.sh [BUILD_DIR] [interplay_soak arguments, e.g. --particles 1000]
# BUILD_DIR (default build/) must be configured (tools/build.sh); JOBS (default 2) sets the build's
# parallelism. Took 25 min (355 s CPU) on two shared cores with the default 300 particles.
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build}"
shift || true
cmake --build "$build" -j "${JOBS:-2}" --target interplay_soak
exec nice -n 10 "$build/bin/interplay_soak" --recording-seconds 0 --synthetic-seconds 3600 "$@"
