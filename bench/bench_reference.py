#!/usr/bin/env python3
"""The 1 mm Kalthoff-Winkler reference case (180,873 points, 1350 steps, notch slots cut) on 2 MPI
ranks, whole, with stock peri/pmb and with peri/pmb/fast in each precision, side by side in one
invocation: set-up and loop time separately, LAMMPS' timing breakdown of the loop, and the crack
metrics of each run (the same physics must give the same metrics).

Each run is `mpirun -np NP lmp -in examples/kalthoff-winkler/kw.in` with the variant's pair style
(the deck's own single `run`); runs are interleaved over the repeats (stock, double, mixed, single,
stock, ...; stock at most --stock-repeats times, it takes 4-5 minutes), and the median of the repeats is
reported per variant.

Set-up = the wall time of the lmp process minus the loop time of the deck's run (start-up, lattice,
atoms, bond families, the fast pair's grid or cache, the precut cuts, the setup force evaluation
and the final dump's `run 0`); the fast pair's own first cache or grid build is printed apart
(`timing yes`).

    . ~/.cache/pericrack/lammps-*/env.sh
    /usr/bin/python3 bench/bench_reference.py [--np 2] [--repeats 3] [--stock-repeats 1]
    --plugin before=/tmp/old/pericrackplugin.so --plugin after=build/pericrackplugin.so
        (a change measured in one run: each fast variant with each plugin, interleaved; stock
        with the first; default the one plugin $PERICRACK_PLUGIN or build/'s)
The fast pair's own times of rank 0 (`timing yes`: cache rebuilds, contact forces, bond forces)
are columns of their own.
"""
import argparse
import os
import pathlib
import re
import shlex
import statistics
import subprocess
import sys
import tempfile
import time

from plate import PLUGIN, ROOT, plugins_of

VARIANTS = {"stock": ("peri/pmb", None), "double": ("peri/pmb/fast", "double"), "mixed": ("peri/pmb/fast", "mixed"),
            "single": ("peri/pmb/fast", "single")}
SECTIONS = ("Pair", "Neigh", "Comm", "Output", "Modify", "Other")


def run(variant, nprocs, workdir, plugin=PLUGIN):
    pair, args = VARIANTS[variant]
    out = pathlib.Path(workdir) / variant
    out.mkdir(parents=True, exist_ok=True)
    cmd = ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", str(nprocs), "lmp", "-in",
           str(ROOT / "examples/kalthoff-winkler/kw.in"), "-var", "kwdir", str(ROOT / "examples/kalthoff-winkler"),
           "-var", "out", str(out), "-var", "plugin", plugin, "-var", "pair", pair, "-log", str(out / "log.lammps"),
           "-screen", "none"]
    if args:
        cmd += ["-var", "precision", args, "-var", "pairtiming", "yes"]
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, env={**os.environ, "OMP_NUM_THREADS": "1"}, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    log = (out / "log.lammps").read_text()
    m = re.search(r"Loop time of (\S+) on \d+ procs for (\d+) steps", log.split("run ${nsteps}")[-1])
    loop = float(m.group(1))
    sec = {}
    for s in SECTIONS:
        mm = re.search(rf"^{s}\s*\|\s*\S*\s*\|\s*(\S+)", log.split("run ${nsteps}")[-1], re.M)
        sec[s] = float(mm.group(1)) if mm else float("nan")
    build = re.search(r"peri/pmb/fast cache: built in (\S+) s", log)
    own = re.findall(r"peri/pmb/fast times: cache (\S+) s \(\d+ builds\), contact (\S+) s(?: \(\d+ contact forces\))?, bonds (\S+) s", log)
    cache, contact, bonds = (float(v) for v in own[-1]) if own else (float("nan"),) * 3
    return dict(wall=wall, loop=loop, setup=wall - loop, first_build=float(build.group(1)) if build else None,
                **sec, cache=cache, contact=contact, bonds=bonds, tips=out / "tips.txt", steps=int(m.group(2)))


def metrics(tips):
    """The paper-definition metrics of the right crack from the run's tips.txt."""
    r = subprocess.run([sys.executable, "-m", "pericrack", "metrics", str(tips)], capture_output=True,
                       text=True, check=True, cwd=ROOT)      # the checkout's package
    return r.stdout


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--np", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--stock-repeats", type=int, default=1)
    ap.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=list(VARIANTS))
    ap.add_argument("--keep", default=None, help="keep the runs' folders here (default: a temporary folder)")
    ap.add_argument("--plugin", action="append", metavar="LABEL=PATH",
                    help="a plugin to measure (repeat it to compare builds in one run)")
    a = ap.parse_args()
    plugins = plugins_of(ap, a.plugin)
    first = next(iter(plugins))
    keys = [(k, lab) for k in a.variants for lab in (plugins if k != "stock" else [first])]
    command = "/usr/bin/python3 bench/bench_reference.py " + " ".join(shlex.quote(x) for x in sys.argv[1:])
    work = pathlib.Path(a.keep or tempfile.mkdtemp(prefix="pericrack-bench-ref-"))
    rows = {key: [] for key in keys}

    def name(key):
        k, lab = key
        return VARIANTS[k][0] + (f" precision {VARIANTS[k][1]}" if VARIANTS[k][1] else "") + \
            (f" ({lab})" if len(plugins) > 1 and k != "stock" else "")
    for rep in range(a.repeats):
        for key in keys:
            if key[0] == "stock" and rep >= a.stock_repeats:
                continue
            r = run(key[0], a.np, work / f"r{rep}" / (key[1] or "plugin"), plugins[key[1]])
            rows[key].append(r)
            print(f"[bench] {name(key)} repeat {rep}: loop {r['loop']:.1f} s, set-up {r['setup']:.1f} s", flush=True)
    base = statistics.median(r["loop"] for r in rows[keys[0]])
    own = ("cache", "contact", "bonds")
    lines = [f"1 mm reference case, {a.np} MPI ranks, the deck's whole run ({rows[keys[0]][0]['steps']} steps); "
             f"median of the repeats (stock {min(a.stock_repeats, a.repeats)}, the others {a.repeats}), interleaved.", "",
             "| pair style | runs | loop (s) | set-up (s) | first grid/cache build (s) | " +
             " | ".join(SECTIONS) + " | fast pair, rank 0: " + ", ".join(own) + " | loop speed-up |",
             "|---|---|---|---|---|" + "---|" * len(SECTIONS) + "---|---|"]
    for key in keys:
        v = rows[key]
        med = lambda q: statistics.median(r[q] for r in v)
        fb = [r["first_build"] for r in v if r["first_build"] is not None]
        lines.append(f"| {name(key)} | {len(v)} | {med('loop'):.1f} | {med('setup'):.1f} | "
                     f"{statistics.median(fb) if fb else float('nan'):.2f} | " +
                     " | ".join(f"{med(s):.1f}" for s in SECTIONS) + " | " +
                     ("-" if key[0] == "stock" else " / ".join(f"{med(q):.1f}" for q in own)) +
                     f" | {base / med('loop'):.2f}x |")
    lines += ["", "Sections: LAMMPS' timing breakdown of the loop, average over ranks (s). Metrics of the "
              "first run of each variant (python3 -m pericrack metrics on its tips.txt):", ""]
    for key in keys:
        lines += [f"{name(key)}:", "", "    " + metrics(rows[key][0]["tips"]).strip().replace("\n", "\n    "), ""]
    if len(plugins) > 1:
        lines += ["Plugins: " + ", ".join(f"{lab} = {p}" for lab, p in plugins.items()), ""]
    lines += [f"Command: `{command}` (runs kept in {work})" if a.keep else f"Command: `{command}`"]
    print("\n".join(lines))


if __name__ == "__main__":
    main()
