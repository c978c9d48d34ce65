#!/usr/bin/env python3
"""Study throughput: N serial cases side by side against the same N cases one after another on
N ranks each, for the 1 mm Kalthoff-Winkler reference and a micro-crack case, in runs per hour.

Each layout runs the same N cases (the reference at N impact speeds of the micro-crack study's
perturbed references, or micro-crack seeds 1..N of 3 mm cracks at n0 in the 15 mm zone) with the
driver (pericrack.run.worker, peri/pmb/fast, the full 117.45 us run) into a fresh scratch folder;
the wall time from the first start to the last finish gives runs per hour. Layouts alternate
over the repeats (side by side, ranks, side by side, ...); medians.

    . ~/.cache/pericrack/lammps-*/env.sh
    /usr/bin/python3 bench/bench_throughput.py [--n 2] [--repeats 1] [--dx 0.001]
"""
import argparse
import pathlib
import shlex
import statistics
import sys
import tempfile
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))
from pericrack.run import worker as kw_worker            # noqa: E402
from pericrack.studies import microcrack as ms           # noqa: E402

CASES = {"reference": lambda n: [("reference", {"vimp": v}, f"j{k}") for k, v in enumerate(ms.jitters(n), 1)],
         "micro-crack": lambda n: [(f"density_1.00_s{k}", {"mclen": 0.003, "zscale": 1, "mcgap": 0.0025}, "")
                                   for k in range(1, n + 1)]}


def one(kind, n, np_, jobs, dx):
    with tempfile.TemporaryDirectory() as tmp:
        cases = [c for name, dvars, sub in CASES[kind](n) for c in kw_worker.case_list(
            [name], dx, pathlib.Path(tmp) / (sub or "cases"), np_, pair="peri/pmb/fast", deck_vars=dvars,
            prefix=f"{sub}/")]
        t0 = time.time()
        states = kw_worker.run_case_list(cases, np_, jobs, echo=lambda *_: None)
        wall = time.time() - t0
    if set(states.values()) != {"ran"}:
        sys.exit(f"{kind}: a case failed: {states}")
    return wall


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=2, help="cases and cores (default 2)")
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--dx", type=float, default=0.001)
    a = ap.parse_args()
    layouts = {f"{a.n} serial side by side": (1, a.n), f"one after another on {a.n} ranks": (a.n, 1)}
    lines = [f"Study throughput at dx = {a.dx * 1e3:g} mm, {a.n} cases per layout, peri/pmb/fast, "
             f"median of {a.repeats} alternating repeat(s).", "",
             "| case | layout | wall for the cases [s] | runs per hour | against ranks |", "|---|---|---|---|---|"]
    for kind in CASES:
        walls = {k: [] for k in layouts}
        for _ in range(a.repeats):
            for k, (np_, jobs) in layouts.items():
                walls[k].append(one(kind, a.n, np_, jobs, a.dx))
        med = {k: statistics.median(v) for k, v in walls.items()}
        base = med[f"one after another on {a.n} ranks"]
        for k in layouts:
            lines.append(f"| {kind} | {k} | {med[k]:.1f} | {3600 * a.n / med[k]:.0f} | {base / med[k]:.2f}x |")
            print(lines[-1], flush=True)
    cmd = "/usr/bin/python3 bench/bench_throughput.py " + " ".join(shlex.quote(x) for x in sys.argv[1:])
    lines += ["", f"Command: `{cmd}`"]
    print("\n".join(lines))


if __name__ == "__main__":
    main()
