#!/usr/bin/env bash
# The project's main job: the Kalthoff-Winkler reference case at the paper's resolution (dx = 1 mm,
# 180,873 points, 1350 steps) on 2 MPI ranks, then its row next to the paper's. About 5 minutes on
# 2 cores. A finished result of the same deck and the same build (plugin bytes, host LAMMPS version)
# in results/kw-dx1mm/ is reused (delete that folder to run again).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
env_sh=$(bash "$root/tools/build.sh" | tail -n 1)
# shellcheck disable=SC1090
. "$env_sh"
export OMP_NUM_THREADS=1
# --force: a result of an older deck or another build is moved aside (kept) and the case run again
exec /usr/bin/python3 "$root/tools/pericrack_driver.py" run reference --dx 0.001 --np 2 --jobs 1 --force
