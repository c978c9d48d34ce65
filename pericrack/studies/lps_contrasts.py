"""Do the micro-crack study's two decisive verdicts survive the state-based model? Its two
contrasts run again with LPS steel at Poisson's ratio 0.3 (the deck's `-var model lps -var nu 0.3`,
pair_style peri/lps/fast): 5 mm micro-cracks at n0 in the 15 mm zone (slower under PMB) and 2 mm
micro-cracks at 0.75 n0 in the 15 mm zone (equivalent under PMB), each against twenty perturbed
LPS references, by the micro-crack study's measurement and statistics (pericrack.studies.microcrack,
pericrack.studies.design): 1 mm, every configuration to 20 seeds (no early stop), the slow cracks
measured by their notch-seeded reruns.

    /usr/bin/python3 -m pericrack study lps-contrasts run    [--results DIR] [--np N] [--seeds 20]
    /usr/bin/python3 -m pericrack study lps-contrasts report [--results DIR] [--page PAGE]
    /usr/bin/python3 -m pericrack study lps-contrasts check-build [--results DIR]

(DIR: default studies/lps-contrasts, laid out as the micro-crack study's folder. `run` is
resumable: it runs what is not finished. After a change of the plugin's sources `check-build`
reruns the finished ones of CHECK_RUNS and, where they give the archived results, records the
new sources in DIR/builds.json, so that `run` goes on with the runs made so far, as
pericrack.studies.microcrack's does.) The report sets each verdict beside the PMB study's.
"""
import argparse
import pathlib

from .. import ROOT
from ..output.tables import markdown, publish
from . import design as study_design
from . import microcrack as ms

ARCHIVE = ROOT / "studies" / "lps-contrasts"
PAIR = "peri/lps/fast"
MODEL = {"model": "lps", "nu": "0.3"}
DX = 0.001
SEEDS = 20
# (cell, configuration) of the two contrasts
CONTRASTS = [("L5_R15", "density_1.00"), ("L2_R15", "density_0.75")]
# the runs check-build reruns, where finished: a reference and the first seed of each contrast
CHECK_RUNS = ("reference/j1/reference", "L5_R15/density_1.00_s1", "L2_R15/density_0.75_s1")
PAGE_BLOCK = "lps-contrasts"
BEGIN = f"<!-- begin: {PAGE_BLOCK} (/usr/bin/python3 -m pericrack study lps-contrasts report --page docs/lps.md) -->"
END = f"<!-- end: {PAGE_BLOCK} -->"


def plan(dx=DX):
    """The micro-crack study's cells (its deck variables) holding only the contrasts' configurations."""
    want = dict(CONTRASTS)
    return [(cell, dvars, [want[cell]]) for cell, dvars, _ in ms.cells(dx) if cell in want]


def run(results=ARCHIVE, seeds=SEEDS, np_=None, jobs=None, echo=print, engine=None):
    ms.run(results, seeds=seeds, dx=DX, np_=np_, jobs=jobs, min_seeds=seeds, pair=PAIR, echo=echo, plan=plan(),
           engine=engine, extra_vars=MODEL)


def check_build(results=ARCHIVE, np_=2, echo=print):
    results = pathlib.Path(results)
    runs = [r for r in CHECK_RUNS if (results / r / "result.json").exists()]
    if not runs:
        raise SystemExit(f"{results}: no finished run of {', '.join(CHECK_RUNS)} to check the build with")
    return ms.check_build(results, runs=tuple(runs), np_=np_, echo=echo)


def verdicts(results, seeds=SEEDS):
    """{row id: verdict row} of the study's verdict table (microcrack.verdict_rows) for the
    contrasts' rows in `results`."""
    rows = ms.report_rows(results, seeds=seeds, dx=DX, plan=plan())
    return {v["id"]: v for v in ms.verdict_rows(rows)}, rows


def report_text(results=ARCHIVE, seeds=SEEDS):
    lps, rows = verdicts(results, seeds)
    pmb, _ = verdicts(ms.ARCHIVE, seeds)
    ref = next((r for r in rows if r["cell"].startswith("reference")), None)
    head = ["row", "configuration", "model", "effect against its reference [interval] (level, runs)",
            "verdict +-25 m/s", "verdict +-50 m/s"]
    body = []
    for rid, p in pmb.items():
        conf = f"{p['cell']} {ms.SHORT[p['config']]}"
        for name, w in (("PMB", p), ("LPS nu = 0.3", lps.get(rid))):
            body.append([rid, conf, name, f"{w['metric']}: {w['effect']}", *w["verdicts"]] if w else
                        [rid, conf, name, "no runs yet", "-", "-"])
    lines = markdown(head, body)
    if ref:
        lines += ["", f"LPS references: {ref['runs']} runs, window speed {ref['window_speed']} m/s."]
    lines += ["", f"Margins {', '.join(f'+-{m:g} m/s' for m in study_design.MARGINS)} (speeds) and one and two "
              "samples (claim 3); the PMB rows are the micro-crack study's (docs/microcracks.md)."]
    return "\n".join(lines) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python3 -m pericrack study lps-contrasts", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--results", default=str(ARCHIVE), help="the runs' folder (default studies/lps-contrasts)")
    common.add_argument("--seeds", type=int, default=SEEDS, help="seeds per configuration (default 20)")
    p = sub.add_parser("run", parents=[common], help="run what is not finished (resumable)")
    p.add_argument("--np", dest="np_", type=int, help="MPI ranks per run (default: pericrack.run.worker.layout)")
    p.add_argument("--engine", help="where the runs go: local (default) or dask:ADDRESS (pericrack.run.engines)")
    p = sub.add_parser("report", parents=[common], help="the verdicts beside the PMB study's")
    p.add_argument("--page", help="also write it into this page, between its markers")
    p = sub.add_parser("check-build", parents=[common], help="rerun finished runs with this build; record it "
                                                             "where they are the same")
    p.add_argument("--np", dest="np_", type=int, default=2, help="MPI ranks (default 2, as the runs)")
    a = ap.parse_args(argv)
    if a.cmd == "run":
        run(pathlib.Path(a.results), a.seeds, np_=a.np_, engine=a.engine)
        return 0
    if a.cmd == "check-build":
        return 0 if check_build(pathlib.Path(a.results), a.np_) else 1
    publish(report_text(pathlib.Path(a.results), a.seeds), a.page, BEGIN, END, ap.error)
    return 0
