#!/usr/bin/env python3
"""Cost and memory per point as the plate grows: stock peri/pmb against peri/pmb/fast on the
Kalthoff-Winkler plate (0.2 x 0.1 x 0.009 m) at several spacings.

At each spacing dx the plate holds (0.2/dx + 1) x (0.1/dx + 1) x 0.009/dx points, horizon
3.015 dx, time step 8.7e-8 s x dx / 1 mm, the velocity field of bench_pair.py (bonds stretch, none
break). Each case runs `run 1` (bond families, the fast style's grid), then `run STEPS`; from the
second run's log: s/step, ns per point-step of the whole loop and of each of LAMMPS' timing
sections (the ranks' average), the balance (the slowest rank's Pair time over the quickest's,
and the most atoms on a rank over the fewest), and the peak memory per rank, also per 1000
points. Each repeat runs every spacing and variant once (1 mm stock, 1 mm fast, ..., 0.4 mm
fast), so that the cases interleave; medians.

    . ~/.cache/pericrack/lammps-*/env.sh
    /usr/bin/python3 bench/bench_scaling.py [--dx 1 0.75 0.5 0.4] [--np 2] [--repeats 3] [--steps 15]
                                            [--variants stock fast single]

(variants: stock peri/pmb, the fast pair in its default double precision, and with `precision
single`; default stock and fast.)
"""
import argparse
import math
import re
import shlex
import statistics
import sys

from plate import plate_deck, plugins_of, run_lmp

# the fast pair's default path auto, in double and in single precision
STYLES = {"stock": "peri/pmb", "fast": "peri/pmb/fast", "single": "peri/pmb/fast precision single"}
SECTIONS = ("Pair", "Neigh", "Comm", "Modify", "Other")
SIZE = (0.2, 0.1, 0.009)


def points(dx):
    """Points along x, y, z: as the Kalthoff-Winkler deck lays them (201 x 101 x 9 at 1 mm)."""
    return [round(SIZE[0] / dx) + 1, round(SIZE[1] / dx) + 1, round(SIZE[2] / dx)]


def deck(style, dx, steps, plugin):
    nx, ny, nz = points(dx)
    return plate_deck(style, nx, ny, nz, dx, plugin) + f"""variable vx atom 32.0+0.5*sin(x*2000.0)
variable vy atom 0.5*cos(y*3000.0)
velocity all set v_vx v_vy 0.0
fix 1 all nve
timestep {8.7e-8 * dx / 0.001:.6e}
thermo 1000
thermo_style custom step time
run 1
run {steps}
"""


def one(style, dx, steps, nprocs, plugin):
    log, _ = run_lmp(deck(style, dx, steps, plugin), nprocs)
    # path auto takes the lattice grid, or the bond cache on a rank whose bonds the grid cannot hold
    path = "-" if style == STYLES["stock"] else ("cache (the grid does not fit)" if "lattice grid does not fit" in log
                                            else "grid")
    last = log[log.rindex("Loop time of"):]
    loop, n = re.search(r"Loop time of (\S+) on \d+ procs for (\d+) steps", last).groups()
    # each section's row of LAMMPS' breakdown: min, avg, max over the ranks (Other has only avg)
    rows = {s: re.search(rf"^{s}\s*\|\s*([^|\s]*)\s*\|\s*([^|\s]+)\s*\|\s*([^|\s]*)", last, re.M).groups() for s in SECTIONS}
    sec = {s: float(avg) for s, (_, avg, _) in rows.items()}
    # the ranks' balance: the slowest rank's Pair time over the quickest's
    pmin, pmax = float(rows["Pair"][0]), float(rows["Pair"][2])
    # and the work each rank holds: its atoms (LAMMPS' Nlocal statistics), the most over the fewest
    amax, amin = (float(v) for v in re.search(r"^Nlocal:\s*\S+ ave\s*(\S+) max\s*(\S+) min", last, re.M).groups())
    mem = max(float(m) for m in re.findall(r"Per MPI rank memory allocation \(min/avg/max\) = \S+ \| \S+ \| (\S+)", log))
    return dict(step=float(loop) / int(n), sections={k: v / int(n) for k, v in sec.items()}, mem=mem, path=path,
                balance=pmax / pmin if pmin > 0 else float("nan"), atoms=amax / amin if amin > 0 else float("nan"))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dx", type=float, nargs="+", default=[1.0, 0.75, 0.5, 0.4], help="spacings [mm]")
    ap.add_argument("--np", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=3)
    # 15 steps: no particle moves half the skin (0.1 mm) at any spacing, so no run re-neighbours
    # (a re-neighbouring in some runs and not in others would weigh in the per point-step cost)
    ap.add_argument("--steps", type=int, default=15)
    ap.add_argument("--variants", nargs="+", choices=list(STYLES), default=["stock", "fast"])
    ap.add_argument("--plugin", action="append", metavar="LABEL=PATH",
                    help="a plugin to measure (repeat it to compare builds in one run: each fast variant with each "
                         "plugin, interleaved; stock with the first)")
    a = ap.parse_args()
    plugins = plugins_of(ap, a.plugin)
    first = next(iter(plugins))
    # (variant, plugin label) -> style, in the order the repeats interleave them
    styles = {(k, lab): STYLES[k] for k in STYLES if k in a.variants for lab in (plugins if k != "stock" else [first])}

    def name(key):
        return STYLES[key[0]] + (f" ({key[1]})" if len(plugins) > 1 and key[0] != "stock" else "")
    command = "/usr/bin/python3 bench/bench_scaling.py " + " ".join(shlex.quote(x) for x in sys.argv[1:])
    head = ["dx [mm]", "points", "style", "path", "s/step", "ns per point-step"] + [f"{s} [ns]" for s in SECTIONS] + [
        "Pair, slowest / quickest rank", "atoms, most / fewest per rank", "peak MB/rank", "MB per 1000 points", "fast / stock"]
    lines = [f"Kalthoff-Winkler plate, {a.np} ranks, {a.steps} steps after a 1-step warm-up run, median of "
             f"{a.repeats} repeat(s), each of every spacing and variant; ns per point-step = s/step x ranks / points "
             "(core time).", "",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    stock = ("stock", first)
    per_point = {k: [] for k in styles}     # ns per point-step at each spacing
    # every repeat runs every spacing and variant once, so that a drift of the machine's speed
    # weighs in all of them alike (the cost at 0.5 mm against 1 mm is a ratio across spacings)
    runs = {(dxmm, k): [] for dxmm in a.dx for k in styles}
    for rep in range(a.repeats):
        for dxmm in a.dx:
            for k, style in styles.items():
                runs[dxmm, k].append(one(style, dxmm * 1e-3, a.steps, a.np, plugins[k[1]]))
                print(f"repeat {rep + 1}: dx {dxmm:g} mm {name(k)}: {runs[dxmm, k][-1]['step']:.4f} s/step",
                      file=sys.stderr, flush=True)
    for dxmm in a.dx:
        n = math.prod(points(dxmm * 1e-3))
        med = {k: dict(step=statistics.median(r["step"] for r in v), mem=statistics.median(r["mem"] for r in v),
                       sections={s: statistics.median(r["sections"][s] for r in v) for s in SECTIONS},
                       balance=statistics.median(r["balance"] for r in v), atoms=v[0]["atoms"], path=v[0]["path"])
               for (d, k), v in runs.items() if d == dxmm}
        for k in styles:
            m = med[k]
            ns = 1e9 * m["step"] * a.np / n
            per_point[k].append(ns)
            lines.append(f"| {dxmm:g} | {n:,} | {name(k)} | {m['path']} | {m['step']:.4f} | {ns:.1f} | "
                         + " | ".join(f"{1e9 * m['sections'][s] * a.np / n:.1f}" for s in SECTIONS)
                         + f" | {m['balance']:.3f} | {m['atoms']:.4f} | {m['mem']:.1f} | {1000 * m['mem'] * a.np / n:.2f} | "
                         + (f"{m['step'] / med[stock]['step']:.3f}" if k != stock and stock in med else "-") + " |")
    lines += ["", "Per point-step against the first spacing: " + "; ".join(
        f"{name(k)} " + ", ".join(f"{v / per_point[k][0]:.2f}" for v in per_point[k]) for k in styles) + ".", ""]
    if len(plugins) > 1:
        lines += ["Plugins: " + ", ".join(f"{lab} = {p}" for lab, p in plugins.items()), ""]
    lines += [f"Command: `{command}`"]
    print("\n".join(lines))


if __name__ == "__main__":
    main()
