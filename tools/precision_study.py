#!/usr/bin/env python3
"""peri/pmb/fast precision mixed against precision double on the Kalthoff-Winkler runs: the
reference case and micro-crack seeds at the same spacing, each run in both precisions; per metric
the per-run difference next to the double path's seed-to-seed spread, and the momentum balance of
plate and impactor.

    . ~/.cache/pericrack/lammps-*/env.sh
    /usr/bin/python3 tools/precision_study.py run    [--dx 0.001] [--seeds 1 2 3 4] [--results DIR]
    /usr/bin/python3 tools/precision_study.py report [--dx 0.001] [--seeds 1 2 3 4] [--results DIR]

Results: DIR/double and DIR/mixed, one driver folder per case (default
~/pericrack-results/precision-dx<mm>mm). `report` prints a markdown table.
"""
import argparse
import json
import pathlib
import statistics
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import pericrack_driver as drv    # noqa: E402
import sweep    # noqa: E402

METRICS = [("pd_initiation_us", "initiation [us]"), ("pd_edge_us", "edge [us]"),
           ("pd_avg_speed", "avg speed init-edge [m/s]"), ("pd_window_speed", "avg speed 52.2-91.4 us [m/s]"),
           ("pd_angle_deg", "angle [deg]"), ("impactor_vy_end", "impactor v_y end [m/s]")]
MIMP = 1.57    # the deck's impactor mass [kg]


def cases(seeds, case):
    return ["reference"] + [f"{case}_s{k}" for k in seeds]


def folders(a):
    root = pathlib.Path(a.results).expanduser() if a.results else sweep.DEFAULT_ROOT / f"precision-dx{a.dx * 1e3:g}mm"
    return {p: root / p for p in ("double", "mixed")}


def run(a):
    for prec, folder in folders(a).items():
        drv.run_cases(cases(a.seeds, a.case), dx=a.dx, results=folder, np_=a.np, jobs=1, pair="peri/pmb/fast",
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
    res = {p: {n: json.loads((drv.case_dir(f[p], drv.canonical(n)) / "result.json").read_text()) for n in names}
           for p in f}
    seeds = names[1:]
    lines = [f"dx = {a.dx * 1e3:g} mm, {a.np} ranks, right crack (paper definitions); micro-crack case "
             f"{a.case}, seeds {', '.join(str(k) for k in a.seeds)}", "",
             "| metric | reference double | reference mixed | seeds: double mean +- sd | seeds: mixed mean +- sd | "
             "seeds: mixed - double, mean (largest) |", "|---|---|---|---|---|---|"]
    for key, label in METRICS:
        val = {p: {n: res[p][n]["metrics"]["R"][key] for n in names} for p in f}
        d = [val["mixed"][n] - val["double"][n] for n in seeds]
        md = statistics.mean(d)
        big = max(d, key=abs)
        sd = {p: statistics.stdev([val[p][n] for n in seeds]) if len(seeds) > 1 else float("nan") for p in f}
        lines.append(f"| {label} | {val['double']['reference']:.4g} | {val['mixed']['reference']:.4g} | "
                     f"{statistics.mean(val['double'][n] for n in seeds):.4g} +- {sd['double']:.3g} | "
                     f"{statistics.mean(val['mixed'][n] for n in seeds):.4g} +- {sd['mixed']:.3g} | "
                     f"{md:+.3g} ({big:+.3g}) |")
    lines += ["", "| run | momentum drift double | momentum drift mixed | wall s double | wall s mixed |",
              "|---|---|---|---|---|"]
    for n in names:
        lines.append(f"| {n} | {momentum_drift(res['double'][n]):.2e} | {momentum_drift(res['mixed'][n]):.2e} | "
                     f"{res['double'][n]['wall_s']:.0f} | {res['mixed'][n]['wall_s']:.0f} |")
    lines += ["", "momentum drift: largest |p(t) - p(0)| of plate plus impactor along y over the run, over the "
              "impactor's initial momentum (result.json series body_py and imp_vy)."]
    print("\n".join(lines))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", choices=["run", "report"])
    ap.add_argument("--dx", type=float, default=0.001)
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4], help="micro-crack seeds (default 1 2 3 4)")
    ap.add_argument("--case", default="density_1.00", help="micro-crack case family (default density_1.00)")
    ap.add_argument("--np", type=int, default=2)
    ap.add_argument("--results", default=None)
    a = ap.parse_args(argv)
    (run if a.what == "run" else report)(a)


if __name__ == "__main__":
    main()
