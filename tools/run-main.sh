#!/usr/bin/env bash
# The project's main job: the Kalthoff-Winkler reference case at the paper's resolution (dx = 1 mm,
# 180,873 points, 1350 steps, notch slots cut) on 2 MPI ranks with pair_style peri/pmb/fast (the
# physics of stock peri/pmb, faster; PERICRACK_PAIR=peri/pmb for the stock one), then its rows next
# to the paper's in one table. About a minute of run on 2 cores with peri/pmb/fast (4-5 min with
# stock). A finished result of the same deck and the same build (plugin bytes, host LAMMPS
# version) in ~/pericrack-results/kw-dx1mm-fast/ (kw-dx1mm/ with stock; $PERICRACK_RESULTS sets
# the root) is reused; delete the folder to run again. The command is the package's:
# `python3 -m pericrack run kw` (docs/driver.md).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
env_sh=$(bash "$root/tools/build.sh" | tail -n 1)
# shellcheck disable=SC1090
. "$env_sh"
export OMP_NUM_THREADS=1
cd "$root"
# --force: a result of an older deck or another build is moved aside (kept) and the case run again
exec /usr/bin/python3 -m pericrack run kw --dx 0.001 --np 2 --jobs 1 --force \
    --pair "${PERICRACK_PAIR:-peri/pmb/fast}"
