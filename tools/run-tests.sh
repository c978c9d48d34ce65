#!/usr/bin/env bash
# The whole test suite: bootstrap/reuse the host LAMMPS, build pericrack, run ctest (C++ unit
# tests) and pytest (LAMMPS-level tests through LAMMPS' Python module, under /usr/bin/python3).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
env_sh=$(bash "$root/tools/build.sh" | tail -n 1)
# shellcheck disable=SC1090
. "$env_sh"
export OMP_NUM_THREADS=1
export PERICRACK_PLUGIN="${BUILD_DIR:-$root/build}/pericrackplugin.so"
ctest --test-dir "${BUILD_DIR:-$root/build}" --output-on-failure
set +e
/usr/bin/python3 -m pytest "$root/tests/python" -q -W ignore::RuntimeWarning "$@"
rc=$?
set -e
# pytest exits 5 when it collected no test: not a failure of the suite
[ "$rc" = 5 ] && { echo "run-tests: pytest collected no tests"; rc=0; }
exit "$rc"
