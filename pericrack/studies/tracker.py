"""Where do the micro-crack study's slow cracks start? Every run of the study tracks each notch's
crack from a seed at the notch tip (kw.in `tracker tip`). A crack that does not run under it
(arrested below half the reference's speed, jump-joined, or without a speed: the tip's crack never
grew past one horizon) may be a shielded stub at the tip while the notch's macro-crack started on
a flank. Its run is rerun with `tracker notch` (compute crack/tip seeded along the whole slot: tip
and both flanks), the same deck, seed and build otherwise, and the study measures such a crack by
its rerun (pericrack.studies.microcrack.measured: the cracks that run under the tip seed keep
theirs; there the notch seed follows the same crack from the same root, which the check measures
on runs whose cracks both run). `study microcrack run` makes these reruns round by round, before
the design decides; this module reports them: each such crack, where its root lies on the slot,
its outcome and window speed under both seeds; the check; and the design's verdicts from the tip
seed only beside the study's.

    /usr/bin/python3 -m pericrack study tracker run    [--results DIR] [--np 2]
    /usr/bin/python3 -m pericrack study tracker report [--results DIR] [--page PAGE]

Selection: every run of the study's configurations (a shared run once, 20 seeds at most) with a
crack whose tip-seeded outcome is not "running" (pericrack.studies.microcrack.slow_runs). Reruns:
DIR/tracker-notch/<cell>/<case>, each with its root.txt (the root's height above the notch tip,
compute crack/tip value 22, every 4.35 us).
"""
import argparse
import pathlib

from . import microcrack as ms
from ..output import tables
from ..output.tables import publish

SUB = ms.TRACKER_SUB
BEGIN = "<!-- begin: tracker (/usr/bin/python3 -m pericrack study tracker report --page docs/microcracks.md) -->"
END = "<!-- end: tracker -->"


def half_speed(results, dx):
    """Half the references' mean window speed: below it a crack does not run (ms.outcomes)."""
    return ms.half_speed(ms.reference_values(results, ms.study_design.REF_RUNS, dx))


def selected(results, dx=0.001, seeds=20, plan=None):
    """ms.slow_runs of the study: the runs holding a crack that does not run under the tip seed."""
    plan = ms.cells(dx) if plan is None else plan
    return ms.slow_runs(pathlib.Path(results), plan, dx, seeds, half_speed(results, dx))


CHECK_CELLS = 3   # the check: one run of each of the first three cells whose cracks both run


def owned(results, dx=0.001, seeds=20, plan=None):
    """The study's values per owned configuration (ms.owned_values), read once for a report."""
    plan = ms.cells(dx) if plan is None else plan
    return list(ms.owned_values(pathlib.Path(results), plan, dx, seeds))


def check_runs(results, dx=0.001, seeds=20, plan=None, values=None):
    """[(cell, config, case, deck vars, {side: crack value})]: for each of the first CHECK_CELLS
    cells of the plan, its first run (configuration order, then seed order) whose two cracks both
    run under the tip seed. values: owned() of the same arguments, if already read."""
    results = pathlib.Path(results)
    plan = ms.cells(dx) if plan is None else plan
    half = half_speed(results, dx)
    out = []
    for cell, cfg, vals in owned(results, dx, seeds, plan) if values is None else values:
        if len(out) == CHECK_CELLS or any(o[0] == cell for o in out):
            continue
        for case, s in ms.by_run(vals).items():
            if len(s) == 2 and all(ms.outcome(v, half) == "running" for v in s.values()):
                out.append((cell, cfg, case, ms.plan_vars(plan, cell), s))
                break
    return out


def run(results, dx=0.001, np_=None, echo=print, engine=None):
    """Rerun the selected runs and the check's with tracker notch (resumable); engine:
    pericrack.run.engines. (`study microcrack run` makes the selected ones itself, round by round.)"""
    results = pathlib.Path(results)
    runs = selected(results, dx) + check_runs(results, dx)
    n, j = ms.kw_worker.layout(len(runs), np_, None, engine)     # np_ None: the faster layout
    # the study's equivalences of builds and decks (builds.json) hold for its reruns too
    return ms.kw_worker.run_case_list(ms.notch_cases(results, runs, dx, n), n, j, echo=echo, engine=engine,
                                      **ms.study_checks(results, reruns=True))


def rows(results, dx=0.001, seeds=20, plan=None, values=None):
    """One row per crack that does not run under the tip seed: its tip-seeded outcome and speed,
    and what the notch-seeded rerun finds (None where the rerun is not finished). values: owned()
    of the same arguments, if already read."""
    results = pathlib.Path(results)
    plan = ms.cells(dx) if plan is None else plan
    half = half_speed(results, dx)
    out = []
    for cell, cfg, tips in owned(results, dx, seeds, plan) if values is None else values:
        for tip, n in zip(tips, ms.measured(results, cell, tips, half)):
            if "tip_outcome" not in n:
                continue
            done = ms.notch_seeded(n)
            out.append({"cell": cell, "config": cfg, "case": tip["case"], "side": tip["side"],
                        "tip_outcome": n["tip_outcome"], "tip_speed": tip["window_speed"],
                        "notch_outcome": ms.outcome(n, half) if done else None,
                        "notch_speed": n["window_speed"] if done else None,
                        "root_mm": n.get("root_mm"), "notch_edge_us": n["edge_us"] if done else None})
    return out


def verdict_rows(results, dx=0.001, seeds=20, plan=None, values=None):
    """Per configuration (a shared one at its owner): the design applied to its window speeds
    tracked from the tip seed only, and to the study's measurement (ms.measured: the rerun cracks'
    notch-seeded values), each at its own looks. values: owned() of the same arguments, if
    already read."""
    results = pathlib.Path(results)
    plan = ms.cells(dx) if plan is None else plan
    ref = ms.reference_values(results, ms.study_design.REF_RUNS, dx)
    y, half = ms.run_speeds(ref), ms.half_speed(ref)
    out = []
    for cell, cfg, vals in owned(results, dx, seeds, plan) if values is None else values:
        cv = ms.measured(results, cell, vals, half)
        missing = sum(bool(v.get("rerun_missing")) for v in cv)
        out.append({"cell": cell, "config": cfg, "replaced": sum(map(ms.notch_seeded, cv)),
                    "missing": missing, "tip": ms.design_test(ms.run_speeds(vals), y),
                    "notch": ms.design_test(ms.run_speeds(cv), y)})
    return out


def verdict_table(vrows):
    m = ms.study_design.MARGINS
    head = ["configuration", "cracks notch-seeded (missing)", "tip seed only: effect [m/s]", f"verdict +-{m[0]:g}",
            f"verdict +-{m[1]:g}", "the study's measurement: effect [m/s]", f"verdict +-{m[0]:g}",
            f"verdict +-{m[1]:g}"]
    body = [[f"{r['cell']} {ms.SHORT[r['config']]}", f"{r['replaced']} ({r['missing']})"]
            + [x for k in ("tip", "notch") for x in (ms._interval_text(r[k]), *(ms.study_design.label(r[k], mm)
                                                                                for mm in m))]
            for r in vrows]
    changed = [r for r in vrows if any(ms.study_design.label(r["tip"], mm) != ms.study_design.label(r["notch"], mm)
                                       for mm in m)]
    note = (f"{len(changed)} of {len(vrows)} configurations would have another verdict from the tip seed only"
            + (": " + ", ".join(f"{r['cell']} {ms.SHORT[r['config']]}" for r in changed) if changed else "") + ".")
    return tables.markdown(head, body) + ["", note]


def check_rows(results, dx=0.001, values=None):
    """The check: per crack of check_runs, its window speed under the tip seed and the notch seed
    (None: not rerun)."""
    out = []
    for cell, _, case, _, sides in check_runs(results, dx, values=values):
        notch = {v["side"]: v for v in ms.crack_values(pathlib.Path(results) / SUB / cell, [case])}
        for side, v in sorted(sides.items()):
            out.append({"cell": cell, "case": case, "side": side, "tip": v["window_speed"],
                        "notch": notch[side]["window_speed"] if side in notch else None})
    return out


def check_text(crs):
    done = [r for r in crs if r["notch"] is not None]
    worst = max((abs(r["notch"] - r["tip"]) for r in done), default=None)
    return (f"Check, cracks that run under the tip seed (one run in each of {CHECK_CELLS} cells: "
            + ", ".join(f"{r['cell']} {r['case']} {r['side']}" for r in crs) + "): "
            + (f"{len(done)} rerun with the notch seed, window speeds differ by at most {worst:.3g} m/s."
               if done else "not rerun yet."))


def _f(x, nd=0):
    return "-" if x is None else f"{x:.{nd}f}"


def table(rs):
    head = ["cell", "run", "crack", "tip seed: outcome", "speed [m/s]", "notch seed: root above tip [mm]",
            "outcome", "speed [m/s]", "edge [us]"]
    body = [[r["cell"], r["case"], r["side"], r["tip_outcome"].replace("_", " "), _f(r["tip_speed"]),
             _f(r["root_mm"], 1), "not run" if r["notch_outcome"] is None else r["notch_outcome"].replace("_", " "),
             _f(r["notch_speed"]), _f(r["notch_edge_us"], 2)] for r in rs]
    done = [r for r in rs if r["notch_outcome"] is not None]
    flank = [r for r in done if r["root_mm"] is not None and r["root_mm"] > 1.0]
    runs = sum(1 for r in done if r["notch_outcome"] == "running")
    summary = (f"{len(rs)} cracks in {len({(r['cell'], r['case']) for r in rs})} runs; rerun {len(done)}: "
               f"{len(flank)} rooted on a flank (more than 1 mm above the tip), {runs} running under the notch seed.")
    return "\n".join(tables.markdown(head, body) + ["", summary]) + "\n"


def report_text(results=ms.ARCHIVE, dx=0.001):
    """The tracker block: the rerun cracks, the check, the verdicts from the tip seed only and the
    study's."""
    values = owned(results, dx)     # the study's result files, read once
    return (table(rows(results, dx, values=values)) + "\n" + check_text(check_rows(results, dx, values)) + "\n\n"
            + "\n".join(verdict_table(verdict_rows(results, dx, values=values))) + "\n")


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python3 -m pericrack study tracker", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--results", default=str(ms.ARCHIVE), help="the micro-crack study's folder")
    p = sub.add_parser("run", parents=[common], help="rerun the selected runs with tracker notch (resumable)")
    p.add_argument("--np", dest="np_", type=int,
                   help="MPI ranks per run (default: pericrack.run.worker.layout; the archive's were run with --np 2)")
    p.add_argument("--engine", help="where the runs go: local (default) or dask:ADDRESS (pericrack.run.engines)")
    p = sub.add_parser("report", parents=[common], help="the table of the selected cracks, and the verdicts "
                                                        "with their notch-seeded values")
    p.add_argument("--page", help="also write it into this page, between its tracker markers")
    a = ap.parse_args(argv)
    if a.cmd == "run":
        run(a.results, np_=a.np_, engine=a.engine)
        return 0
    publish(report_text(a.results), a.page, BEGIN, END, ap.error)
    return 0
