#!/usr/bin/env python3
"""Overhead of fix peri/impactor on a large PMB plate: no fix vs. impactor far away vs. in contact.

Times the run loop ("Loop time" of the LAMMPS log, setup excluded) of `steps` steps, takes the
median of `repeats` runs per case and prints time per step and the ratio to the run without the
fix. The whole-step ratio is limited by the machine's noise (several % on shared cores), so
the fix's own cost is also given from LAMMPS' timer: the "Modify" section (all fixes' hooks, here
fix nve plus the impactor) minus that of the run without the impactor, relative to the step time
without it. Default plate: the Kalthoff-Winkler plate's size at 1 mm spacing (200 x 100 x 9 mm, 180,000
points), hit on its -x edge by the 1.57 kg, 50 mm diameter cylinder at 32 m/s.

    . ~/.cache/pericrack/lammps-*/env.sh
    /usr/bin/python3 bench/bench_impactor.py [--nx 200 --ny 100 --nz 9 --dx 0.001]
        [--steps 10] [--repeats 3] [--np 1] [--contact kinematic|penalty]
"""
import argparse
import os
import pathlib
import re
import shutil
import statistics
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "python"))
from peri_setup import block  # noqa: E402


def case_script(a, case):
    s = block(a.nx, a.ny, a.nz, dx=a.dx, plugin=str(a.plugin))
    s += "timestep 8.7e-8\nfix 1 all nve\n"
    if case != "none":
        cy, cz = 0.5 * (a.ny - 1) * a.dx, 0.5 * (a.nz - 1) * a.dx
        # "contact": flat face just touching the -x edge (points at x = 0); "far": 0.5 m away
        gap = 1e-7 if case == "contact" else 0.5
        contact = "kinematic" if a.contact == "kinematic" else f"penalty {a.k}"
        s += (f"fix imp all peri/impactor cylinder axis x center {-0.05 - gap} {cy} {cz} radius 0.025 "
              f"length 0.1 mass 1.57 velocity 32 0 0 contact {contact} units box\n")
        s += "thermo_style custom step f_imp[4] f_imp[10]\n"
    s += f"thermo {a.steps}\nrun {a.steps}\n"
    return s


def loop_time(script, workdir, nprocs):
    workdir.mkdir(parents=True, exist_ok=True)
    (workdir / "in.lmp").write_text(script)
    cmd = ["lmp", "-in", "in.lmp", "-log", "log.lammps", "-nocite", "-screen", "none"]
    if nprocs > 1:
        cmd = [shutil.which("mpirun") or "mpirun", "--allow-run-as-root", "--oversubscribe",
               "-np", str(nprocs), *cmd]
    subprocess.run(cmd, cwd=workdir, check=True, env=dict(os.environ, OMP_NUM_THREADS="1"))
    log = (workdir / "log.lammps").read_text()
    m = re.search(r"Loop time of ([0-9.eE+-]+)", log)
    if not m:
        raise RuntimeError(f"no loop time in {workdir}/log.lammps")
    modify = re.search(r"^Modify\s*\|\s*\S+\s*\|\s*(\S+)", log, re.M)
    contact = re.findall(r"^\s*\d+\s+\S+\s+(\S+)\s*$", log, re.M)
    return float(m.group(1)), float(modify.group(1)), contact[-1] if contact else "-"


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--nx", type=int, default=200)
    p.add_argument("--ny", type=int, default=100)
    p.add_argument("--nz", type=int, default=9)
    p.add_argument("--dx", type=float, default=0.001)
    p.add_argument("--steps", type=int, default=10)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--np", type=int, default=1)
    p.add_argument("--contact", choices=["kinematic", "penalty"], default="kinematic")
    p.add_argument("--k", type=float, default=1.0e18, help="penalty K (force/volume/length)")
    p.add_argument("--plugin", type=pathlib.Path, default=ROOT / "build" / "pericrackplugin.so")
    a = p.parse_args()
    if not a.plugin.exists():
        sys.exit(f"{a.plugin} not built: run tools/build.sh")

    cases = ["none", "far", "contact"]
    times = {c: [] for c in cases}
    modify = {c: [] for c in cases}
    ncontact = {}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(a.repeats):
            for c in cases:    # interleaved, so drifts of the machine load hit all cases alike
                t, tm, n = loop_time(case_script(a, c), pathlib.Path(tmp) / f"{c}{r}", a.np)
                times[c].append(t / a.steps)
                modify[c].append(tm / a.steps)
                ncontact[c] = n
    npts = a.nx * a.ny * a.nz
    print(f"plate {a.nx} x {a.ny} x {a.nz} = {npts} points, {a.steps} steps, median of {a.repeats}, "
          f"{a.np} rank(s), contact {a.contact}")
    base = statistics.median(times["none"])
    mod0 = statistics.median(modify["none"])
    for c in cases:
        med = statistics.median(times[c])
        own = (statistics.median(modify[c]) - mod0) / base
        print(f"{c:8s} {med:10.5f} s/step  ratio {med / base:7.4f}  fix cost (Modify timer) {100 * own:6.3f}%  "
              f"particles in contact {ncontact[c]}  (all: {' '.join(f'{t:.5f}' for t in times[c])})")


if __name__ == "__main__":
    main()
