"""peri/pmb/fast precision mixed or single against precision double on the Kalthoff-Winkler runs:
the reference case and micro-crack seeds at the same spacing, each run in both precisions; per
metric the per-run difference next to the double path's seed-to-seed spread, broken bonds, and the
momentum balance of plate and impactor.

    . ~/.cache/pericrack/lammps-*/env.sh
    /usr/bin/python3 -m pericrack study precision run    [--precision mixed|single] [--dx 0.001] [--seeds 1 2 3 4] [--results DIR]
    /usr/bin/python3 -m pericrack study precision report [--precision mixed|single] [--dx 0.001] [--seeds 1 2 3 4] [--results DIR]

Results: DIR/double and DIR/<precision>, one driver folder per case (default
~/pericrack-results/precision-dx<mm>mm). `report` prints a markdown table.
"""
import argparse
import json

import numpy as np
import pathlib
import statistics

from ..analysis.files import read_dump
from ..cases import kw as kw_cases
from ..run import sweep
from ..run.worker import run_cases

METRICS = [("pd_initiation_us", "initiation [us]"), ("pd_edge_us", "edge [us]"),
           ("pd_avg_speed", "avg speed init-edge [m/s]"), ("pd_window_speed", "avg speed 52.2-91.4 us [m/s]"),
           ("pd_angle_deg", "angle [deg]"), ("impactor_vy_end", "impactor v_y end [m/s]")]
MIMP = 1.57    # the deck's impactor mass [kg]


def cases(seeds, case):
    return ["reference"] + [f"{case}_s{k}" for k in seeds]


def folders(a):
    root = pathlib.Path(a.results).expanduser() if a.results else sweep.DEFAULT_ROOT / f"precision-dx{a.dx * 1e3:g}mm"
    return {p: root / p for p in ("double", a.precision)}


def run(a):
    for prec, folder in folders(a).items():
        run_cases(cases(a.seeds, a.case), dx=a.dx, results=folder, np_=a.np, jobs=1, pair="peri/pmb/fast",
                      deck_vars={"precision": prec})


def momentum_drift(res):
    """largest |p(t) - p(0)| of plate plus impactor along y over the run, over the impactor's
    initial momentum"""
    s = res["series"]
    p = [b + MIMP * v for b, v in zip(s["body_py"], s["imp_vy"])]
    return max(abs(q - p[0]) for q in p) / abs(MIMP * s["imp_vy"][0])


def report(a):
    f = folders(a)
    names = cases(a.seeds, a.case)
    res = {p: {n: json.loads((kw_cases.case_dir(f[p], kw_cases.canonical(n)) / "result.json").read_text()) for n in names}
           for p in f}
    seeds = names[1:]
    q = a.precision
    lines = [f"dx = {a.dx * 1e3:g} mm, {a.np} ranks, right crack (paper definitions); micro-crack case "
             f"{a.case}, seeds {', '.join(str(k) for k in a.seeds)}", "",
             f"| metric | reference double | reference {q} | seeds: double mean +- sd | seeds: {q} mean +- sd | "
             f"seeds: {q} - double, mean (largest) |", "|---|---|---|---|---|---|"]
    # (a metric a run does not reach, e.g. the edge of a crack that stops, is left out: "(k of n)")
    fmt = lambda v: "-" if v is None else f"{v:.4g}"
    for key, label in METRICS:
        val = {p: {n: res[p][n]["metrics"]["R"][key] for n in names} for p in f}
        both = [n for n in seeds if val[q][n] is not None and val["double"][n] is not None]
        d = [val[q][n] - val["double"][n] for n in both]
        stat = {}
        for p in f:
            v = [val[p][n] for n in seeds if val[p][n] is not None]
            sd = statistics.stdev(v) if len(v) > 1 else float("nan")
            stat[p] = f"{statistics.mean(v):.4g} +- {sd:.3g}" + (f" ({len(v)} of {len(seeds)})" if len(v) < len(seeds) else "")
        diff = f"{statistics.mean(d):+.3g} ({max(d, key=abs):+.3g})" if d else "-"
        lines.append(f"| {label} | {fmt(val['double']['reference'])} | {fmt(val[q]['reference'])} | "
                     f"{stat['double']} | {stat[q]} | {diff} |")
    lines += ["", f"| run | momentum drift double | momentum drift {q} | total damage at 91.35 us double / {q} | "
              f"largest position difference [m] | largest velocity difference / largest speed | wall s double / {q} |",
              "|---|---|---|---|---|---|---|"]
    damage = {p: {} for p in f}
    for n in names:
        (head, a, _), (_, b, _) = (read_dump(kw_cases.case_dir(f[p], kw_cases.canonical(n)) / "dump.1050.lammpstrj")
                                   for p in ("double", q))
        col = {c: head.index(c) for c in ("x", "y", "z", "vx", "vy", "vz", "c_dmg")}
        pos = [col["x"], col["y"], col["z"]]
        vel = [col["vx"], col["vy"], col["vz"]]
        dx = np.abs(a[:, pos] - b[:, pos]).max()
        dv = np.abs(a[:, vel] - b[:, vel]).max() / np.abs(a[:, vel]).max()
        damage["double"][n], damage[q][n] = a[:, col["c_dmg"]].sum(), b[:, col["c_dmg"]].sum()
        lines.append(f"| {n} | {momentum_drift(res['double'][n]):.2e} | {momentum_drift(res[q][n]):.2e} | "
                     f"{a[:, col['c_dmg']].sum():.6g} / {b[:, col['c_dmg']].sum():.6g} | {dx:.2g} | {dv:.2g} | "
                     f"{res['double'][n]['wall_s']:.0f} / {res[q][n]['wall_s']:.0f} |")
    lines += ["", "momentum drift: largest |p(t) - p(0)| of plate plus impactor along y over the run, over the "
              "impactor's initial momentum (result.json series body_py and imp_vy). Damage, positions and "
              "velocities: the dumps at step 1050 (91.35 us), atoms by ID."]
    if len(seeds) > 1:
        dd = [damage[q][n] - damage["double"][n] for n in seeds]
        lines += ["", f"Total damage at 91.35 us over the seeds: double {statistics.mean(damage['double'][n] for n in seeds):.6g} "
                  f"+- {statistics.stdev(damage['double'][n] for n in seeds):.3g}, {q} - double {statistics.mean(dd):+.3g} "
                  f"(largest {max(dd, key=abs):+.3g})."]
    print("\n".join(lines))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", choices=["run", "report"])
    ap.add_argument("--precision", choices=["mixed", "single"], default="mixed",
                    help="the precision compared with double (default mixed)")
    ap.add_argument("--dx", type=float, default=0.001)
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4], help="micro-crack seeds (default 1 2 3 4)")
    ap.add_argument("--case", default="density_1.00", help="micro-crack case family (default density_1.00)")
    ap.add_argument("--np", type=int, default=2)
    ap.add_argument("--results", default=None)
    a = ap.parse_args(argv)
    (run if a.what == "run" else report)(a)
