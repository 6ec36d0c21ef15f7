#!/usr/bin/env bash
# Runs the Python module's pytest suite: run_pytest.sh PYTHON TEST_DIR. Exits 77 (ctest: skipped)
# when the interpreter has no pytest or numpy.
set -euo pipefail
python=$1
tests=$2
if ! "$python" -c 'import pytest, numpy' >/dev/null 2>&1; then
  echo "skipped: $python has no pytest or numpy (Debian: python3-pytest python3-numpy)"
  exit 77
fi
exec "$python" -m pytest -q -p no:cacheprovider "$tests"
