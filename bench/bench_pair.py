#!/usr/bin/env python3
"""Stock pair_style peri/pmb against peri/pmb/fast on the full Kalthoff-Winkler plate.

Full plate: 201 x 101 x 9 points at dx = 1 mm (182,709 points), horizon 3.015 dx, maraging steel,
skin 0.1 mm, time step 8.7e-8 s, a uniform 32 m/s velocity along x plus a small deterministic
velocity field so that bonds stretch (no bond breaks in these few steps).

Each case runs `run 1` first (bond families, the fast style's cache and the memory report), then
`run STEPS`, whose "Loop time" / STEPS is the time per step (its final step computes energies in
both styles, as a thermo step does). The fast style's cache is rebuilt only on re-neighbouring
steps; its cost per rebuild is measured apart from the steps (keyword `timing yes`) and
printed. Peak memory is the max of LAMMPS' "Per MPI rank memory allocation" lines. Cases are
interleaved over the repeats (stock, fast, stock, fast, ...) so that drifts of a noisy machine hit
both alike; medians are reported, and the ratio is of the medians.

    . ~/.cache/pericrack/lammps-*/env.sh
    /usr/bin/python3 bench/bench_pair.py [--np 1 2] [--repeats 3] [--steps 30] [--out docs/performance.md]

Two thermo settings per rank count: `thermo_style custom step time` as in the Kalthoff-Winkler
deck (no energy computed), and LAMMPS' default (energy and virial on the run's last step).
"""
import argparse
import pathlib
import re
import shlex
import statistics
import sys

from plate import plate_deck, run_lmp
# the stock pair and each path and precision of the fast one (its pair_style keywords)
VARIANTS = {"stock": "peri/pmb",
            "cache": "peri/pmb/fast path cache",
            "grid-unblocked": "peri/pmb/fast path grid block 1048576",
            "grid": "peri/pmb/fast path grid",
            "mixed": "peri/pmb/fast path grid precision mixed",
            "single": "peri/pmb/fast path grid precision single",
            # state-based LPS, the steel at nu = 0.3, stock and fast (opt-in: --variants lps lps-fast)
            "lps": "peri/lps",
            "lps-fast": "peri/lps/fast"}
# memory-traffic estimate of the issue: one pass over ~10 M bonds, "a few tens of ms per step
# per core"; taken as 30 ms for the ~9.4 M bonds of this plate
ESTIMATE_S_PER_STEP_CORE = 0.030


def deck(style, steps, energy):
    return plate_deck(style) + f"""variable vx atom 32.0+0.5*sin(x*2000.0)
variable vy atom 0.5*cos(y*3000.0)
velocity all set v_vx v_vy 0.0
fix 1 all nve
timestep 8.7e-8
thermo 1000
{"" if energy else "thermo_style custom step time"}
run 1
run {steps}
"""


def run(style, steps, nprocs, energy):
    if style.startswith("peri/pmb/fast"):
        style += " timing yes"
    log, stdout = run_lmp(deck(style, steps, energy), nprocs)
    loops = re.findall(r"Loop time of (\S+) on \d+ procs for (\d+) steps", log)
    loop, n = float(loops[-1][0]), int(loops[-1][1])
    mem = max(float(m) for m in
              re.findall(r"Per MPI rank memory allocation \(min/avg/max\) = \S+ \| \S+ \| (\S+)", log))
    builds = None
    m = re.search(r"peri/pmb/fast times: cache (\S+) s \((\d+) builds\)", stdout)
    if m:
        builds = float(m.group(1)) / max(1, int(m.group(2)))
    return dict(step=loop / n, mem=mem, rebuild=builds)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--np", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--steps", type=int, default=30)
    ap.add_argument("--out", default=None, help="also write the table to this markdown file")
    ap.add_argument("--variants", nargs="+", default=[k for k in VARIANTS if not k.startswith("lps")], choices=list(VARIANTS),
                    help="pair styles to compare, the first is the base of the speed-up "
                         "(default: all: " + ", ".join(f"{k} = {v}" for k, v in VARIANTS.items()) + ")")
    ap.add_argument("--thermo", nargs="+", default=["step", "energy"], choices=["step", "energy"],
                    help="thermo settings: step = 'step time' (no energy), energy = LAMMPS' default")
    ap.add_argument("--print-deck", type=int, metavar="STEPS", default=None,
                    help="print the fast style's deck with STEPS steps (thermo 'step time') and exit")
    a = ap.parse_args()
    if a.print_deck is not None:
        print(deck(VARIANTS["grid"], a.print_deck, False))
        return
    command = "/usr/bin/python3 bench/bench_pair.py " + " ".join(shlex.quote(x) for x in sys.argv[1:])
    lines = [f"Full Kalthoff-Winkler plate, 201 x 101 x 9 points (dx = 1 mm, 182,709 points, "
             f"delta = 3.015 dx), {a.steps} steps after a 1-step warm-up run, median of "
             f"{a.repeats} interleaved repeats.", "",
             "| ranks | thermo | style | s/step | peak MB/rank | cache build (s) | speed-up | "
             "step / traffic estimate |",
             "|---|---|---|---|---|---|---|---|"]
    styles = {k: VARIANTS[k] for k in a.variants}
    base = a.variants[0]
    for nprocs, energy in [(n, e == "energy") for n in a.np for e in a.thermo]:
        rows = {k: [] for k in styles}
        for _ in range(a.repeats):
            for k, style in styles.items():
                rows[k].append(run(style, a.steps, nprocs, energy))
        med = {k: {q: statistics.median(r[q] for r in v) for q in ("step", "mem")} for k, v in rows.items()}
        est = ESTIMATE_S_PER_STEP_CORE / nprocs
        for k in styles:
            reb = [r["rebuild"] for r in rows[k] if r["rebuild"] is not None]
            sp = med[base]["step"] / med[k]["step"]
            rb = f"{statistics.median(reb):.3f}" if reb else "-"
            th = "pe, press" if energy else "step time"
            lines.append(f"| {nprocs} | {th} | {styles[k]} | {med[k]['step']:.4f} | {med[k]['mem']:.1f} | {rb} | "
                         f"{sp:.2f}x | {med[k]['step'] / est:.1f}x |")
            print(lines[-1], flush=True)
    lines += ["", "thermo 'step time' (as in the Kalthoff-Winkler deck): no step computes energies; "
              "'pe, press' (LAMMPS' default thermo style): the last step of the run computes energy "
              "and virial. cache build = the fast style's cache time per build (mean over the run's "
              "builds: the first full one, which lays out the lattice grid or reorders the partner rows, "
              "costs most; later ones, on re-neighbouring steps, are included in s/step).", "",
              f"speed-up = {a.variants[0]} median / this median; step / traffic estimate = s/step over "
              f"{ESTIMATE_S_PER_STEP_CORE * 1000:.0f} ms / ranks (the issue's memory-traffic estimate for "
              f"one pass over ~10 M bonds per core).", "", f"Command: `{command}`"]
    text = "\n".join(lines) + "\n"
    print(text)
    if a.out:
        out = pathlib.Path(a.out)
        old = out.read_text() if out.exists() else ""
        # in an existing document, replace only the previous output (its first line up to its
        # Command line), keeping the prose around it
        start = old.find(lines[0].split(",")[0])
        end = old.find("Command: `/usr/bin/python3 bench/bench_pair.py", max(start, 0))
        if start >= 0 and end >= 0:
            end = old.find("\n", end) + 1 or len(old)
            text = old[:start] + text + old[end:]
        out.write_text(text)


if __name__ == "__main__":
    main()
