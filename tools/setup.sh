#!/usr/bin/env bash
# Installs the Debian packages interplay needs to build, test and plot. Idempotent: packages that
# are already installed are left alone, and apt-get is not called at all when nothing is missing.
# chromium (with a font for its text) runs the browser test of `interplay view` headless; the test
# drives it over the DevTools protocol from Python's standard library, so nothing comes from npm.
# clang and its runtimes (libclang-rt-dev: ASan, UBSan, TSan, libFuzzer) are the second compiler
# and the sanitizer builds (tools/sanitize.sh). OpenMPI (libopenmpi-dev, openmpi-bin) runs eval, fit
# and scale as ranks under mpirun (docs/cluster.md) and its tests (label mpi).
set -euo pipefail
packages=(
  build-essential cmake ninja-build pkg-config
  libeigen3-dev libtbb-dev libbenchmark-dev libgtest-dev libgmock-dev
  libpugixml-dev libgeographiclib-dev nlohmann-json3-dev libcli11-dev librandom123-dev
  python3 python3-matplotlib python3-dev python3-numpy python3-pytest pybind11-dev
  chromium fonts-liberation
  clang libclang-rt-dev
  libopenmpi-dev openmpi-bin
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} Debian packages present"
  exit 0
fi
echo "setup: installing ${missing[*]}"
sudo_cmd=()
[ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
"${sudo_cmd[@]}" apt-get update -qq
DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
