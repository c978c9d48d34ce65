#!/usr/bin/env python3
"""What each pericrack feature costs per step on the full Kalthoff-Winkler plate, used and unused.

One invocation runs, interleaved and repeated, the same 201 x 101 x 9 plate (dx = 1 mm, stock
pair_style peri/pmb unless --pair) with: nothing of the plugin; fix peri/precut (16 micro-cracks)
refreshing its run damage every step or every 50 steps; fix peri/impactor far from the plate or
pressed against it; compute crack/tip defined but not invoked, or invoked every step through thermo;
fix peri/timestep checking for non-finite values every step. Each run does `run 1` first (bond
families, peri/pmb/fast's grid) and times the second run. Prints the median time per step (LAMMPS'
loop time) and the ratio to the plain run; median of --repeats. These machines are noisy: quote the ratios, and rerun when they look odd.

    /usr/bin/python3 bench/bench_features.py [--steps 10] [--repeats 3] [--np 1] [--pair peri/pmb]
(with the host's env.sh sourced: tools/build.sh prints its path)."""
import argparse
import re
import statistics

from plate import plate_deck, run_lmp

FEATURES = {
    "plain": "",
    "precut every 1": "region z1 block 40 60 30 50 INF INF units lattice\n"
                      "fix mc all peri/precut random count 16 region z1 length 5 z -1 9 seed 3 every 1\n",
    "precut every 50": "region z1 block 40 60 30 50 INF INF units lattice\n"
                       "fix mc all peri/precut random count 16 region z1 length 5 z -1 9 seed 3 every 50\n",
    "impactor far away": "fix imp all peri/impactor cylinder axis y center 100 300 4 radius 25 length 100 "
                         "mass 1.57 velocity 0 -32 0\n",
    "impactor in contact": "fix imp all peri/impactor cylinder axis y center 100 149.5 4 radius 25 length 100 "
                           "mass 1.57 velocity 0 -32 0\n",
    "crack/tip not invoked": "compute tip all crack/tip seed 75 50 4\n",
    "timestep guard, finite check every step": "fix dtc all peri/timestep\n",
    "crack/tip every step": "compute tip all crack/tip seed 75 50 4\nthermo_style custom step c_tip[4]\n"
                            "thermo 1\n",
}


def deck(feature, steps, pair):
    return plate_deck(pair) + f"""fix 1 all nve
timestep 8.7e-8
thermo_style custom step time
thermo {steps}
{FEATURES[feature]}run 1
run {steps}
"""


def loop_time(script, nprocs):
    log, _ = run_lmp(script, nprocs)
    # the timed run is the second: the first one sets up the bond families and, with
    # peri/pmb/fast, its lattice grid (built on the first step when no fix builds the families
    # before the setup force call)
    m = re.findall(r"Loop time of (\S+) on \d+ procs for (\d+) steps", log)[-1]
    return float(m[0]) / int(m[1])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--np", type=int, default=1)
    ap.add_argument("--pair", default="peri/pmb")
    a = ap.parse_args()
    times = {f: [] for f in FEATURES}
    for _ in range(a.repeats):
        for f in FEATURES:
            times[f].append(loop_time(deck(f, a.steps, a.pair), a.np))
    base = statistics.median(times["plain"])
    print(f"full plate 201x101x9, {a.pair}, {a.np} rank(s), {a.steps} steps, median of {a.repeats}")
    print("| scene | s/step | ratio to plain |")
    print("|---|---|---|")
    for f, t in times.items():
        print(f"| {f} | {statistics.median(t):.4f} | {statistics.median(t) / base:.3f} |")


if __name__ == "__main__":
    main()
