"""Where do the micro-crack study's slow cracks start? The study tracks each notch's crack from a
seed at the notch tip (kw.in `tracker tip`). A crack that does not run under it (arrested below
half the reference's speed, jump-joined, or without a speed: the tip's crack never grew past one
horizon) may be a shielded stub at the tip while the notch's macro-crack started on a flank. Their
runs are rerun here with `tracker notch` (compute crack/tip seeded along the whole slot: tip and
both flanks), the same deck, seed and build otherwise, and each such crack is reported as what the
notch-seeded tracker finds: where its root lies on the slot, and its window speed. The report
then sets the design's verdicts beside the design applied with each rerun crack's notch-seeded
values in place of its tip-seeded ones (the cracks that run under the tip seed keep theirs: there
the notch seed follows the same crack from the same root, which `check` measures on runs whose
cracks both run).

    /usr/bin/python3 -m pericrack study tracker run    [--results DIR] [--np 2]
    /usr/bin/python3 -m pericrack study tracker report [--results DIR] [--page PAGE]

Selection: every run of the study's configurations (a shared run once, 20 seeds at most) with a
crack whose tip-seeded outcome is not "running" (pericrack.studies.microcrack.outcomes). Reruns: DIR/tracker-notch/<cell>/<case>, each with its
root.txt (the root's height above the notch tip, compute crack/tip value 22, every 4.35 us).
"""
import argparse
import pathlib

import numpy as np

from . import microcrack as ms
from ..output import tables
from ..output.tables import publish

SUB = ms.TRACKER_SUB
BEGIN = "<!-- begin: tracker (/usr/bin/python3 -m pericrack study tracker report --page docs/microcracks.md) -->"
END = "<!-- end: tracker -->"
SELECTED = ("arrested", "jump_joined", "no_speed")


def outcome(v, half):
    """The outcome of one crack (ms.outcomes' classes): running, arrested, jump_joined, no_speed."""
    return next(k for k, n in ms.outcomes([v], half).items() if n)


def half_speed(results, dx):
    """Half the references' mean window speed: below it a crack does not run (ms.outcomes)."""
    return ms.half_speed(ms.reference_values(results, ms.study_design.REF_RUNS, dx))


def by_run(vals):
    """{case: {side: crack value}} of a configuration's crack values, in seed order."""
    out = {}
    for v in vals:
        out.setdefault(v["case"], {})[v["side"]] = v
    return out


def selected(results, dx=0.001, seeds=20, plan=None):
    """[(cell, config, case, deck vars, {side: tip-seeded crack value})] of the runs holding a
    crack of a SELECTED outcome, in the plan's order."""
    results = pathlib.Path(results)
    plan = ms.cells(dx) if plan is None else plan
    half = half_speed(results, dx)
    out = []
    for cell, cfg, vals in ms.owned_values(results, plan, dx, seeds):
        dvars = ms.plan_vars(plan, cell)
        for case, sides in by_run(dict(v, outcome=outcome(v, half)) for v in vals).items():
            if any(s["outcome"] in SELECTED for s in sides.values()):
                out.append((cell, cfg, case, dvars, sides))
    return out


CHECK_CELLS = 3   # the check: one run of each of the first three cells whose cracks both run


def check_runs(results, dx=0.001, seeds=20, plan=None):
    """[(cell, config, case, deck vars, {side: crack value})]: for each of the first CHECK_CELLS
    cells of the plan, its first run (configuration order, then seed order) whose two cracks both
    run under the tip seed."""
    results = pathlib.Path(results)
    plan = ms.cells(dx) if plan is None else plan
    half = half_speed(results, dx)
    out = []
    for cell, cfg, vals in ms.owned_values(results, plan, dx, seeds):
        if len(out) == CHECK_CELLS or any(o[0] == cell for o in out):
            continue
        for case, sides in by_run(vals).items():
            if len(sides) == 2 and all(outcome(v, half) == "running" for v in sides.values()):
                out.append((cell, cfg, case, ms.plan_vars(plan, cell), sides))
                break
    return out


def run(results, dx=0.001, np_=2, echo=print, engine=None):
    """Rerun the selected runs with tracker notch (resumable); engine: pericrack.run.engines."""
    results = pathlib.Path(results)
    # the study's equivalences of plugin sources (builds.json) hold for its reruns too; their deck
    # is the current one (tracker notch is not a variable of the archive's earlier decks)
    same = ms.study_builds.load(results)
    batch = [c for cell, _, case, dvars, _ in selected(results, dx) + check_runs(results, dx)
             for c in ms.kw_worker.case_list([case], dx, results / SUB / cell, np_, pair="peri/pmb/fast",
                                             deck_vars=dict(dvars, tracker="notch"), prefix=f"{cell}/")]
    return ms.kw_worker.run_case_list(
        batch, np_, 1 if engine in (None, "local") else None, echo=echo, engine=engine,
        build=lambda: ms.study_builds.canonical_build(ms.kw_worker.build_id(), same),
        canon=ms.study_builds.recorded_canon(same))


def root_height(folder, side):
    """The root's height above the notch tip [mm] at the run's end (root.txt), or None."""
    f = pathlib.Path(folder) / "root.txt"
    if not f.exists():
        return None
    rows = np.loadtxt(f, comments="#", ndmin=2)
    return float(1e3 * rows[-1, 2 if side == "L" else 3])


def rows(results, dx=0.001):
    """One row per selected crack: its tip-seeded outcome and speed, and what the notch-seeded
    rerun finds (None where the rerun is not finished)."""
    results = pathlib.Path(results)
    half = half_speed(results, dx)
    out = []
    for cell, cfg, case, _, sides in selected(results, dx):
        folder = results / SUB / cell
        notch = {v["side"]: v for v in ms.crack_values(folder, [case])}
        for s, tip in sorted(sides.items()):
            if tip["outcome"] not in SELECTED:
                continue
            n = notch.get(s)
            out.append({"cell": cell, "config": cfg, "case": case, "side": s, "tip_outcome": tip["outcome"],
                        "tip_speed": tip["window_speed"], "notch_outcome": None if n is None else outcome(n, half),
                        "notch_speed": None if n is None else n["window_speed"],
                        "root_mm": None if n is None else root_height(folder / case, s),
                        "notch_edge_us": None if n is None else n["edge_us"]})
    return out


def corrected(results, cell, vals, half):
    """A configuration's crack values with each crack that does not run under the tip seed
    replaced by its notch-seeded rerun's (where the rerun is finished); and how many were
    replaced and how many are still missing."""
    folder = pathlib.Path(results) / SUB / cell
    reruns, out, done, missing = {}, [], 0, 0
    for v in vals:
        if outcome(v, half) not in SELECTED:
            out.append(v)
            continue
        if v["case"] not in reruns:
            reruns[v["case"]] = {n["side"]: n for n in ms.crack_values(folder, [v["case"]])}
        n = reruns[v["case"]].get(v["side"])
        out.append(v if n is None else dict(n, case=v["case"]))
        done, missing = done + (n is not None), missing + (n is None)
    return out, done, missing


def verdict_rows(results, dx=0.001, seeds=20, plan=None):
    """Per configuration (a shared one at its owner): the design applied to its window speeds under
    the tip seed, and applied to them with the rerun cracks' notch-seeded values (its own looks:
    where the design would have stopped with those values)."""
    results = pathlib.Path(results)
    plan = ms.cells(dx) if plan is None else plan
    ref = ms.reference_values(results, ms.study_design.REF_RUNS, dx)
    y, half = ms.run_speeds(ref), ms.half_speed(ref)
    out = []
    for cell, cfg, vals in ms.owned_values(results, plan, dx, seeds):
        cv, done, missing = corrected(results, cell, vals, half)
        out.append({"cell": cell, "config": cfg, "replaced": done, "missing": missing,
                    "tip": ms.design_test(ms.run_speeds(vals), y), "notch": ms.design_test(ms.run_speeds(cv), y)})
    return out


def verdict_table(vrows):
    m = ms.study_design.MARGINS
    head = ["configuration", "cracks rerun (missing)", "tip seed: effect [m/s]", f"verdict +-{m[0]:g}",
            f"verdict +-{m[1]:g}", "rerun cracks notch-seeded: effect [m/s]", f"verdict +-{m[0]:g}",
            f"verdict +-{m[1]:g}"]
    body = [[f"{r['cell']} {ms.SHORT[r['config']]}", f"{r['replaced']} ({r['missing']})"]
            + [x for k in ("tip", "notch") for x in (ms._interval_text(r[k]), *(ms.study_design.label(r[k], mm)
                                                                                for mm in m))]
            for r in vrows]
    changed = [r for r in vrows if any(ms.study_design.label(r["tip"], mm) != ms.study_design.label(r["notch"], mm)
                                       for mm in m)]
    note = (f"{len(changed)} of {len(vrows)} configurations change a verdict"
            + (": " + ", ".join(f"{r['cell']} {ms.SHORT[r['config']]}" for r in changed) if changed else "") + ".")
    return tables.markdown(head, body) + ["", note]


def check_rows(results, dx=0.001):
    """The check: per crack of check_runs, its window speed under the tip seed and the notch seed
    (None: not rerun)."""
    out = []
    for cell, _, case, _, sides in check_runs(results, dx):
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
    """The tracker block: the rerun cracks, the check, the verdicts with their notch-seeded values."""
    return (table(rows(results, dx)) + "\n" + check_text(check_rows(results, dx)) + "\n\n"
            + "\n".join(verdict_table(verdict_rows(results, dx))) + "\n")


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python3 -m pericrack study tracker", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--results", default=str(ms.ARCHIVE), help="the micro-crack study's folder")
    p = sub.add_parser("run", parents=[common], help="rerun the selected runs with tracker notch (resumable)")
    p.add_argument("--np", dest="np_", type=int, default=2, help="MPI ranks per run (default 2)")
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
