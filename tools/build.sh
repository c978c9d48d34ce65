#!/usr/bin/env bash
# Bootstrap (or reuse) the host LAMMPS, then configure and build pericrack into build/.
# Prints the path of the host's env.sh on its last line. BUILD_DIR overrides build/;
# PERICRACK_CMAKE_ARGS adds configure options (tools/sanitize.sh: -DPERICRACK_SANITIZE=ON).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${BUILD_DIR:-$root/build}
env_sh=$(bash "$root/tools/bootstrap-lammps.sh" | tail -n 1)
# shellcheck disable=SC2086
cmake -S "$root" -B "$build" -DPERICRACK_LAMMPS_ENV="$env_sh" ${PERICRACK_CMAKE_ARGS:-} >"$build.configure.log" 2>&1 \
  || { cat "$build.configure.log" >&2; echo "build.sh: cmake configure failed" >&2; exit 1; }
cmake --build "$build" -j "$(nproc)" >&2
echo "$env_sh"
