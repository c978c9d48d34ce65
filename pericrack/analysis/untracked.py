"""Which cracks of a Kalthoff-Winkler sweep has the path not followed, and why: for every crack
whose continuous length (compute crack/tip value 13, pericrack.analysis.speed) stays below --min mm,
the run-cracked particles (run damage > 0.3) of its half of the plate at the 30.5 us dump and the
one nearest the notch tip. Near the tip (a few mm): the crack starts at the notch but the path had
no root; far up the notch's flank: the crack starts at the flank next to a micro-crack, not at the
tip the compute is seeded at.

    /usr/bin/python3 -m pericrack untracked RESULTS [--min 20]
"""
import argparse
import json
import pathlib

import numpy as np

from . import speed as cs
from .files import dump_files, read_dump
from .metrics import WINDOW


def run_damage_column(head):
    """Index of the dump's run-damage column: a peri/precut fix's per-atom column 2 (f_mc[2], or
    f_notch[2] without micro-cracks), else damage/atom (c_dmg). Not the last column: the dumps
    end with the impactor's contact force f_imp[1..3]."""
    for k, name in enumerate(head):
        if name.startswith("f_") and name.endswith("[2]") and not name.startswith("f_imp"):
            return k
    return head.index("c_dmg")


def untracked(results, min_mm=20.0):
    rows = []
    for d in sorted(pathlib.Path(results).iterdir()):
        if not (d / "result.json").exists() or not (d / "path.txt").exists():
            continue
        res = json.loads((d / "result.json").read_text())
        dx = res["params"]["dx"]
        dumps = list(dump_files(d).values())
        for s in "LR":
            m = cs.speed_metrics(cs.load_path(d / "path.txt", "tip" + s), dx, WINDOW, advance=5 * dx)
            if m["continuous_length"] * 1e3 >= min_mm or len(dumps) < 2:
                continue
            head, a, _ = read_dump(dumps[1])
            x, y, rd = a[:, head.index("x")], a[:, head.index("y")], a[:, run_damage_column(head)]
            seed = res["seeds"][s]
            cr = ((x > 0) if s == "R" else (x < 0)) & (rd > 0.3)
            dist = np.hypot(x[cr] - seed[0], y[cr] - seed[1])
            k = int(np.argmin(dist)) if cr.any() else None
            rows.append({"case": d.name, "crack": s, "continuous_mm": m["continuous_length"] * 1e3,
                         "run_cracked": int(cr.sum()),
                         "nearest_mm": None if k is None else float(dist[k] * 1e3),
                         "nearest_at_mm": None if k is None else (float(x[cr][k] * 1e3), float(y[cr][k] * 1e3))})
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("results", help="a sweep's results folder (one sub-folder per case)")
    ap.add_argument("--min", type=float, default=20.0, help="continuous length below which a crack counts [mm]")
    a = ap.parse_args(argv)
    print("| case | crack | continuous length [mm] | run-cracked particles at 30.5 us | nearest to the notch tip [mm] | at (x, y) [mm] |")
    print("|---|---|---|---|---|---|")
    for r in untracked(a.results, a.min):
        at = "-" if r["nearest_at_mm"] is None else "(%.1f, %.1f)" % r["nearest_at_mm"]
        near = "-" if r["nearest_mm"] is None else "%.1f" % r["nearest_mm"]
        print(f"| {r['case']} | {r['crack']} | {r['continuous_mm']:.1f} | {r['run_cracked']} | {near} | {at} |")
    return 0
