#!/usr/bin/env bash
# The Python module as `cmake --install` installs it: into a temporary prefix, then imported from
# there (not from the build tree) by a clean interpreter, which runs an Engine on the built-in map.
# Usage: test_installed.sh CMAKE BUILD_DIR PYTHON MODULE_DIR (MODULE_DIR relative to the prefix).
set -euo pipefail
cmake=$1
build=$2
python=$3
module_dir=$4
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$cmake" --install "$build" --prefix "$tmp/prefix" --component python > "$tmp/install.log"
ls "$tmp/prefix/$module_dir"/interplay*.so > /dev/null
if ! "$python" -c 'import numpy' > /dev/null 2>&1; then
  echo "python installed: module installed; import skipped: $python has no numpy (Debian: python3-numpy)"
  exit 0
fi
cd "$tmp"
env -u PYTHONPATH PYTHONPATH="$tmp/prefix/$module_dir" PYTHONNOUSERSITE=1 "$python" - "$tmp/prefix/$module_dir" "$build" <<'PY'
import os, sys
import numpy as np
import interplay
where, build = sys.argv[1], sys.argv[2]
path = os.path.realpath(interplay.__file__)
assert path.startswith(os.path.realpath(where)), f"imported {path}, not from the install in {where}"
assert not path.startswith(os.path.realpath(build)), f"imported {path} from the build tree"
e = interplay.Engine("builtin:intersection4", config='{"particles": 100, "seed": 1}', threads=1)
for k in range(3):
    t = 0.2 * k
    e.update(t, np.array([1], dtype=np.int64), np.array([[1.75, -30.0 + 6.0 * t, 1.5708, 6.0]]))
assert len(e.intentions()) == 1
print(f"python installed: imported {os.path.basename(path)} from the install prefix, version {interplay.__version__}")
PY
