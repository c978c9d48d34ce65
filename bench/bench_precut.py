#!/usr/bin/env python3
"""Cost of fix peri/precut on the full Kalthoff-Winkler plate (201 x 101 x 9 points, dx = 1 mm).

Measures, side by side in one invocation: the time to place and to cut 10,000 random micro-cracks,
and the time per step and peak memory of the stock run against the same run with the fix (whose
run-damage column is refreshed every `every` steps). Median of repeats; ratios are what to quote.

    /usr/bin/python3 bench/bench_precut.py [--np 1] [--repeats 3] [--steps 20] [--cracks 10000]
(run with the host's env.sh sourced; tools/build.sh prints its path)."""
import argparse
import re
import statistics

from plate import plate_deck, run_lmp


def deck(cracks, steps, every, length="1.5 3"):
    fix = ""
    if cracks:
        fix = (f"region pop block 1 199 1 99 INF INF units lattice\n"
               f"fix cut all peri/precut random count {cracks} region pop length {length} z -1 9 seed 7 "
               f"every {every}\n")
    return plate_deck() + f"""{fix}fix 1 all nve
timestep 8.7e-8
thermo {steps}
run {steps}
"""


def run(script, nprocs):
    log, _ = run_lmp(script, nprocs)
    loop = float(re.search(r"Loop time of (\S+)", log).group(1))
    steps = int(re.search(r"for (\d+) steps", log).group(1))
    mem = float(re.search(r"Per MPI rank memory allocation \(min/avg/max\) = \S+ \| \S+ \| (\S+)", log).group(1))
    place = re.search(r"placed \d+ micro-cracks in \d+ attempts in (\S+) s", log)
    cut = re.search(r"cracks cut (\d+) bonds in (\S+) s", log)
    return dict(step=loop / steps, mem=mem, place=float(place.group(1)) if place else None,
                cut=float(cut.group(2)) if cut else None, bonds=int(cut.group(1)) if cut else None)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--np", type=int, default=1)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--cracks", type=int, default=10000)
    ap.add_argument("--every", type=int, default=1)
    ap.add_argument("--length", default="1.5 3", help="micro-crack length or range, lattice units (mm)")
    a = ap.parse_args()
    rows = {"stock": [], "precut": []}
    for _ in range(a.repeats):    # interleaved, so drifts of a noisy machine hit both alike
        rows["stock"].append(run(deck(0, a.steps, a.every), a.np))
        rows["precut"].append(run(deck(a.cracks, a.steps, a.every, a.length), a.np))
    med = {k: {q: statistics.median(r[q] for r in v) for q in ("step", "mem")} for k, v in rows.items()}
    p = rows["precut"]
    print(f"full plate 201x101x9, {a.np} rank(s), {a.steps} steps, median of {a.repeats}; "
          f"{a.cracks} random through-thickness micro-cracks of length {a.length} mm, "
          f"run damage every {a.every} step(s)")
    print("| path | s/step | peak MB/rank | place cracks (s) | cut bonds (s) | bonds cut |")
    print("|---|---|---|---|---|---|")
    print(f"| stock peri/pmb | {med['stock']['step']:.4f} | {med['stock']['mem']:.1f} | - | - | - |")
    print(f"| + peri/precut | {med['precut']['step']:.4f} | {med['precut']['mem']:.1f} | "
          f"{statistics.median(r['place'] for r in p):.3f} | {statistics.median(r['cut'] for r in p):.3f} | "
          f"{p[0]['bonds']} |")
    print(f"ratio step time precut/stock = {med['precut']['step'] / med['stock']['step']:.3f}, "
          f"memory = {med['precut']['mem'] / med['stock']['mem']:.3f}")


if __name__ == "__main__":
    main()
