#!/usr/bin/env python3
"""One run of 250 steps against the same run split 150 + 100 (two run commands): the largest
position and velocity difference at the end. docs/restart.md quotes its output.

  PYTHONPATH=. /usr/bin/python3 tests/python/split_check.py [--styles precut,impactor,tstep,crack] [--dt 5e-8] [--s0 0.002] [--np 1]
"""
import argparse
import pathlib
import subprocess
import tempfile

import numpy as np

from pericrack.run.lammps import child_env, lmp_command

ROOT = pathlib.Path(__file__).resolve().parents[2]
DX = 0.002
STYLES = {
    "precut": "fix cut all peri/precut segment 10.5 -1 10.5 4.5 -1 6",
    "impactor": "fix imp all peri/impactor cylinder axis x center 0.0485 0.009 0.005 radius 0.004 "
                "length 0.02 mass 0.05 velocity -40 0 0 contact kinematic units box",
    "tstep": "fix dtc all peri/timestep set 0.5",
    "crack": "compute tip all crack/tip seed 4 4 2 units lattice",
}


def deck(plugin, styles, s0, dt):
    delta = 3.015 * DX
    c = 12 * 191e9 / (np.pi * delta ** 4)
    s = f"""units si
boundary s s s
atom_style peri
atom_modify map array
lattice sc {DX}
region box block -0.5 19.5 -0.5 9.5 -0.5 5.5 units lattice
create_box 1 box
create_atoms 1 box
set group all density 8000
set group all volume {DX ** 3}
plugin load {plugin}
pair_style peri/pmb
pair_coeff * * {c:.10e} {delta:.10e} {s0} 0.0
neighbor 0.0004 bin
neigh_modify delay 0 every 1 check yes
region left block INF 4.5 INF INF INF INF units lattice
group left region left
velocity left set -30 5 0 units box
fix 1 all nve
"""
    s += "".join(STYLES[w] + "\n" for w in styles)
    if "tstep" not in styles:
        s += f"timestep {dt}\n"
    return s


def final_state(script, wd, nprocs):
    wd.mkdir(parents=True, exist_ok=True)
    (wd / "in.lmp").write_text(script + "dump f all custom 1 final.txt id x y z vx vy vz\n"
                               "dump_modify f sort id format float %.17g\nrun 0 post no\n")
    subprocess.run(lmp_command(["-in", "in.lmp", "-log", "log.lammps", "-nocite", "-screen", "none"], nprocs),
                   cwd=wd, check=True, env=child_env())
    d = np.loadtxt(wd / "final.txt", skiprows=9)
    return d[np.argsort(d[:, 0])]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--styles", default="", help="comma-separated: " + ",".join(STYLES))
    ap.add_argument("--dt", default="5e-8", help="time step [s] (without tstep)")
    ap.add_argument("--s0", default="0.002", help="critical stretch (1.0: no bond breaks)")
    ap.add_argument("--np", type=int, default=1, help="MPI ranks")
    ap.add_argument("--plugin", default=str(ROOT / "build" / "pericrackplugin.so"))
    a = ap.parse_args()
    styles = [w for w in a.styles.split(",") if w]
    s = deck(a.plugin, styles, a.s0, a.dt)
    with tempfile.TemporaryDirectory() as tmp:
        one = final_state(s + "run 250\n", pathlib.Path(tmp) / "one", a.np)
        two = final_state(s + "run 150\nrun 100\n", pathlib.Path(tmp) / "two", a.np)
    print(f"styles {styles or 'stock only'} dt {a.dt} s0 {a.s0} np {a.np}: max |dx| "
          f"{np.abs(one[:, 1:4] - two[:, 1:4]).max():.2e} m, max |dv| {np.abs(one[:, 4:] - two[:, 4:]).max():.2e} m/s")


if __name__ == "__main__":
    main()
