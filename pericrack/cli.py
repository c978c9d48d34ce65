"""Kalthoff-Winkler cases of the paper through LAMMPS' Python module (examples/kalthoff-winkler/kw.in).

Verbs of `python3 -m pericrack` (see --help of each):
  run CASE...            run the named cases (kw = reference, crescent, density_<m>_s<k>, area_<A>_s<k>)
  sweep NAME             run a sweep: reference | densities | areas | crescent | all, then tabulate
  report NAME|CASE...    tables and figures of a sweep or of named cases from finished results only
  list NAME|CASE...      the cases and their state
  gen-crescent           rewrite examples/kalthoff-winkler/crescents/arcs.in

Results: ~/pericrack-results/kw-dx<mm>mm[-fast]/<case>/ unless --results ($PERICRACK_RESULTS sets
the root), outside the checkout. Figures (report, run, sweep; pericrack.output.figures): damage maps at
91.35 us in mm with a colour bar, crack speed per series in the 52.2-91.4 us window (the paper's
Figs. 9 and 12, marked values also in <label>_speed.json), micro-crack layouts (Figs. 7 and 10),
tip paths, impactor velocity, continuous speed per case.

Each case runs in its own process (`mpirun -np N` when N > 1; the worker uses mpi4py), several cases
side by side when the cores allow (--jobs). The runner is pericrack.run.sweep's (the same for any deck):
a case folder holding a finished result.json is never run again (resume); if its parameters differ
from the requested ones the driver stops, naming what differs, unless --force, which moves the old
folder aside (never deletes it). A result records the build that made it (sha256 of the plugin's
bytes, the host LAMMPS version); one of another build is not reused either: the driver stops,
--force runs it again, --accept-build keeps it as it is. The worker reads the crack tips and the
impactor through the LAMMPS library interface every sample (50 paper steps), not from logs.

A worker dies with its driver (the kernel signals it when the driver dies, even by kill -9), and
holds the lock of its case folder (worker.lock, fcntl.flock) while it runs: a second worker in the
same folder refuses to start, and a driver leaves a locked folder alone. The worker writes only
relative to its folder (its working directory), so a folder renamed under it keeps its writer.

The driver is this command line over a small library, one module per part, each importable
(tests/python/test_kw_library.py):
  pericrack.cases.kw    the cases: names, deck variables, parameters, sweeps, the paper's labels
  pericrack.run.worker   the worker that drives LAMMPS, the build a result records, run_cases()
  pericrack.analysis.results  the metrics of a finished case: case_metrics(), load_results()
  pericrack.output.report   tables and figures from finished results: write_tables(), make_figures()
This module re-exports their public functions (`from pericrack import cli`:
sweep_cases(), run_cases(), case_metrics(), write_tables(), make_figures(), ...). Your own deck:
pericrack.run.sweep."""
import argparse
import math
import pathlib
import re
import sys

from .run import sweep
from .cases.kw import (AREAS, CASE_ALIASES, CASE_NAMES, DECK, DENSITIES, KWDIR, MAP_SAMPLE, PAPER_CSV, RAYLEIGH_STEEL,
                      ROOT, SAMPLE_US, SWEEPS, WINDOW, canonical, case_dir, case_groups, case_params, case_spec,
                      crescent_include, crescent_segments, deck_hash, group_of, load_paper, paper_label,
                      series_groups, sweep_cases)
from .analysis.results import (METRICS, PD_METRICS, case_metrics, crack_metrics_of, load_results,
                        path_metrics, plate_geometry)
from .run.worker import build_id, default_results, lammps_version, plugin_sha256, run_cases, state_of
from .output.report import main_table, make_figures, path_rows, publish_tips, table_rows, write_tables

__all__ = [  # the library's public names, re-exported from their modules
    "AREAS", "CASE_NAMES", "DECK", "DENSITIES", "KWDIR", "MAP_SAMPLE", "METRICS", "PAPER_CSV", "PD_METRICS",
    "RAYLEIGH_STEEL", "ROOT", "SAMPLE_US", "SWEEPS", "WINDOW", "build_id", "canonical", "case_dir",
    "case_groups", "case_metrics", "case_params", "case_spec", "crack_metrics_of",
    "crescent_include", "crescent_segments", "deck_hash", "default_results", "group_of", "lammps_version",
    "load_paper", "load_results", "main_table", "make_figures", "paper_label", "path_metrics", "path_rows",
    "plate_geometry", "plugin_sha256", "publish_tips", "run_cases", "series_groups", "state_of",
    "sweep_cases", "table_rows", "write_tables",
]


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    ap = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="Results go to ~/pericrack-results/kw-dx<mm>mm[-fast]/ unless --results (outside the checkout; "
               "$PERICRACK_RESULTS sets the root). Each subcommand has its own --help. Your own deck over a grid "
               "of variables and seeds: python3 -m pericrack deck --help. docs/driver.md has worked examples.")
    sub = ap.add_subparsers(dest="cmd", required=True, metavar="{run,sweep,report,list,gen-crescent}")
    select = argparse.ArgumentParser(add_help=False)      # which results: every subcommand but gen-crescent
    select.add_argument("--dx", type=float, default=0.002,
                        help="lattice spacing [m] (default 0.002; 0.001 = the paper's 180,873 points)")
    select.add_argument("--results", help="results folder, one sub-folder per case (default "
                                           "~/pericrack-results/kw-dx<mm>mm, -fast appended with --pair "
                                           "peri/pmb/fast; $PERICRACK_RESULTS sets the root)")
    select.add_argument("--seeds", nargs="+", default=["5"], metavar="K",
                        help="seeds of the random cases of a sweep name (a case name carries its own seed, "
                             "e.g. density_1.00_s3): " + sweep.SEEDS_HELP.split(": ", 1)[1] + "; default 5 (seeds 1..5)")
    select.add_argument("--nsample", type=int, default=27,
                        help="4.35 us samples to run (default 27 = 117.45 us, the paper's run)")
    select.add_argument("--s0-rule", default="energy", choices=["energy", "fixed"],
                        help="critical stretch on coarse lattices: energy (default: s0 = 0.01 sqrt(3.015 mm / "
                             "delta), the paper's fracture energy at any dx) or fixed (0.01)")
    select.add_argument("--pair", default="peri/pmb", choices=["peri/pmb", "peri/pmb/fast", "peri/lps", "peri/lps/fast", "peri/lps/omp"],
                        help="pair style (default peri/pmb; peri/pmb/fast: the same physics, faster, see "
                             "docs/performance.md; peri/lps with --var model lps [--var nu NU]: the "
                             "state-based model, docs/lps.md; peri/lps/fast: the same run as peri/lps, faster)")
    select.add_argument("--var", nargs=2, action="append", default=[], metavar=("NAME", "VALUE"),
                        help="a further deck variable, e.g. --var dtfrac 0.25 (time step as a fraction of the "
                             "stable one); see the head of examples/kalthoff-winkler/kw.in; repeatable")
    output = argparse.ArgumentParser(add_help=False)
    output.add_argument("--out", help="folder for tables and figures (default: the results folder); with --out "
                                      "also each case's tips series (<label>_tips.csv, or "
                                      "<label>_tips/<case>_tips.csv for several cases)")
    output.add_argument("--label", help="name stem of the tables and figures (default: the sweep's name, else "
                                        "run-<cases>)")
    running = argparse.ArgumentParser(add_help=False)
    running.add_argument("--np", dest="np_", type=int, default=1, metavar="N", help="MPI ranks per case (default 1)")
    running.add_argument("--jobs", type=int, metavar="N", help="cases side by side (default: cores // np)")
    running.add_argument("--force", action="store_true",
                         help="move aside finished results with other parameters or of another build (kept as "
                              "<case>.old-<time>), and run again")
    running.add_argument("--accept-build", action="store_true",
                         help="reuse finished results of another build (plugin or host LAMMPS) as they are")
    running.add_argument("--engine", help="where the cases run: local (this machine, the default) or dask:ADDRESS (a dask.distributed scheduler; pericrack.run.engines)")
    sweeps = "; ".join(f"{k}: {v}" for k, v in SWEEPS.items())
    p = sub.add_parser("run", parents=[select, running, output], help="run the named cases, then tables and figures",
                       description="Run the named cases not finished yet (a finished one with the same parameters "
                                   "and build is reused), then write tables and figures of them.")
    p.add_argument("cases", nargs="+", metavar="CASE", help="case names: " + CASE_NAMES)
    p = sub.add_parser("sweep", parents=[select, running, output], help="run a named sweep, then tables and figures",
                       description="Run the cases of a sweep not finished yet, then write its tables and figures.")
    p.add_argument("sweep", metavar="SWEEP", choices=list(SWEEPS), help="the sweep: " + sweeps)
    p = sub.add_parser("report", parents=[select, output], help="tables and figures from finished results only",
                       description="Tables and the paper's figures (damage maps, speed per series as Figs. 9/12, "
                                   "micro-crack layouts as Figs. 7/10) from the finished cases; runs nothing. "
                                   "Cases not finished are listed as missing.")
    p.add_argument("what", nargs="+", metavar="SWEEP_OR_CASE",
                   help="a sweep (" + ", ".join(SWEEPS) + ") or case names (" + CASE_NAMES + ")")
    p = sub.add_parser("list", parents=[select], help="the cases of a sweep (or named cases) and their state",
                       description="Each case, its folder and its state: new, done, failed, partial, mismatch "
                                   "(other parameters), rebuilt (another build), running.")
    p.add_argument("what", nargs="+", metavar="SWEEP_OR_CASE",
                   help="a sweep (" + ", ".join(SWEEPS) + ") or case names")
    sub.add_parser("gen-crescent", help="rewrite examples/kalthoff-winkler/crescents/arcs.in",
                   description="Rewrite examples/kalthoff-winkler/crescents/arcs.in (the arcs crescent "
                               "pattern, -var crescent arcs) from crescent_segments().")
    a = ap.parse_args(argv)
    if a.cmd == "gen-crescent":
        (KWDIR / "crescents" / "arcs.in").write_text(crescent_include())
        return 0
    try:
        if a.dx <= 0 or not math.isfinite(a.dx):
            raise ValueError(f"--dx: a positive spacing in m, not {a.dx}")
        if a.nsample < 1:
            raise ValueError(f"--nsample: at least 1, not {a.nsample}")
        if getattr(a, "np_", 1) < 1 or (getattr(a, "jobs", None) is not None and a.jobs < 1):
            raise ValueError("--np and --jobs: at least 1")
        seeds = sweep.parse_seeds(a.seeds)
        results = pathlib.Path(a.results).expanduser() if a.results else default_results(a.dx, a.pair)
        if a.cmd == "run":
            names = [CASE_ALIASES.get(c, c) for c in a.cases]
        elif a.cmd == "sweep":
            names = sweep_cases(a.sweep, seeds)
        else:
            names = []
            for w in a.what:
                names += sweep_cases(w, seeds) if w in SWEEPS else [CASE_ALIASES.get(w, w)]
        for n in names:
            case_spec(n)
        label = a.sweep if a.cmd == "sweep" else (a.what[0] if a.cmd in ("report", "list") and len(a.what) == 1
                                                  and a.what[0] in SWEEPS else
                                                  "run-" + "-".join(dict.fromkeys(canonical(c) for c in names))[:60])
        if getattr(a, "label", None):
            if not re.fullmatch(r"[A-Za-z0-9._+-]+", a.label):
                raise ValueError(f"--label: letters, digits, '.', '_', '+', '-' only, not {a.label!r}")
            label = a.label
        if a.cmd == "list":
            for n in names:
                print(f"{n:22s} {canonical(n):22s} "
                      f"{state_of(results, n, case_params(n, a.dx, a.nsample, a.s0_rule, a.pair, dict(a.var)), build_id)}")
            return 0
        if a.cmd == "report" and not results.is_dir():
            raise ValueError(f"--results: no results folder {results}")
        states = {}
        if a.cmd in ("run", "sweep"):
            states = run_cases(names, a.dx, results, a.np_, a.jobs, a.nsample, a.s0_rule, a.force,
                               pair=a.pair, deck_vars=dict(a.var), accept_build=a.accept_build, engine=a.engine)
    except (ValueError, RuntimeError) as e:
        print(f"pericrack: {e}", file=sys.stderr)
        return 2
    csv_p, md_p = write_tables(label, names, results, a.out)
    figs = make_figures(label, names, results, a.out)
    if a.out:
        tips = publish_tips(label, names, results, a.out)
        if tips:
            print(f"[driver] tips series: {len(tips)} file(s) in {tips[0].parent}")
    print(main_table(names, results))
    print(f"[driver] tables of every definition: {csv_p} {md_p}")
    for f in figs:
        print(f"[driver] figure: {f}")
    failed = [n for n, s in states.items() if s == "failed"]
    if failed:
        print(f"[driver] FAILED cases: {' '.join(failed)}", file=sys.stderr)
        return 1
    return 0
