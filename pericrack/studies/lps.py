"""Does the Kalthoff-Winkler reference change under the state-based model? The 1 mm reference run
with LAMMPS' peri/lps (the deck's `-var model lps`) at Poisson's ratio 0.25 and 0.3, beside the
PMB reference of the convergence study (dx0.001: peri/pmb/fast, the same deck with `energy yes`)
and the paper, with the convergence study's definitions (pericrack.studies.convergence: thresholds
3.015 mm, the paper's at 1 mm).

    /usr/bin/python3 -m pericrack study lps run    [--results DIR] [--np 2]
    /usr/bin/python3 -m pericrack study lps report [--results DIR] [--page PAGE] [--figure PNG]

(DIR: default studies/lps; a run is DIR/nu<NU>/reference, as `python3 -m pericrack run reference
--dx 0.001 --np 2 --pair peri/lps --var model lps --var nu NU --var energy yes --results DIR/nu<NU>`
leaves it.) Both LPS runs keep PMB's fracture energy G0 (the critical stretch from the LPS relation,
docs/lps.md); at nu = 0.25 the LPS steel has PMB's bulk modulus and critical stretch, so any
difference there is the model's (the state-based force, the dilatation near the crack faces and
the free surfaces), not the material's.
"""
import argparse
import pathlib

from .. import ROOT
from ..cases import kw as kw_cases
from ..output.tables import markdown, publish
from ..run.worker import run_cases
from . import convergence
from .microcrack import damage_map, keep_layer
from ..output import figures as kw_figures

ARCHIVE = ROOT / "studies" / "lps"
PMB = convergence.ARCHIVE / "dx0.001" / "reference"
POISSON = ("0.25", "0.3")
PAGE_BLOCK = "lps-kalthoff-winkler"
BEGIN = f"<!-- begin: {PAGE_BLOCK} (/usr/bin/python3 -m pericrack study lps report --page docs/lps.md) -->"
END = f"<!-- end: {PAGE_BLOCK} -->"
# the columns: (key of convergence.level, header, kind)
COLUMNS = [("init_us", "initiation [us]", "t"), ("edge_us", "edge [us]", "t"), ("side_us", "side [us]", "t"),
           ("v_inplane", "init-edge speed [m/s]", "v"), ("v_window", "window speed 52.2-91.4 us [m/s]", "v"),
           ("v_continuous", "continuous path speed [m/s]", "v"), ("angle", "angle [deg]", "a"),
           ("g_over_g0", "G/G0 at 117.45 us", "g")]


def deck_vars(nu):
    return {"model": "lps", "nu": nu, "energy": "yes"}


def run(results=ARCHIVE, np_=2, echo=print):
    results = pathlib.Path(results)
    for nu in POISSON:
        run_cases(["reference"], dx=0.001, results=results / f"nu{nu}", np_=np_, jobs=1, pair="peri/lps",
                  deck_vars=deck_vars(nu), echo=echo)
        keep_layer(results / f"nu{nu}" / "reference")    # the figure's damage map, kept in the repository


def rows(results=ARCHIVE):
    """[(label, convergence.level row)] of the PMB reference and each finished LPS run."""
    out = [("PMB (peri/pmb/fast)", convergence.level(PMB))]
    for nu in POISSON:
        f = pathlib.Path(results) / f"nu{nu}" / "reference"
        if (f / "result.json").exists():
            out.append((f"LPS nu = {nu} (peri/lps)", convergence.level(f)))
    return out


def figure(out, results=ARCHIVE):
    """The damage maps at 91.35 us (mid-thickness layer) of the PMB reference and each LPS run
    whose map is there (the full one where it ran, else the layer the repository keeps); the path
    written, or None without any LPS map."""
    keep_layer(PMB)     # the PMB run's layer too, for a clone without its full map
    panels = [(f"{label}, 91.35 us", damage_map(f)) for label, f in
              [("PMB (peri/pmb/fast)", PMB)] + [(f"LPS nu = {nu} (peri/lps)", pathlib.Path(results) / f"nu{nu}" / "reference")
                                                for nu in POISSON]]
    panels = [x for x in panels if x[1] is not None]
    if not any(label.startswith("LPS") for label, _ in panels):
        return None
    out = pathlib.Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    kw_figures.damage_maps(panels, out)
    return out


def table(rs):
    paper = kw_cases.load_paper()["reference"]
    head = ["model", "dt [s]", "wall [s]"] + [h for _, h, _ in COLUMNS]
    body = [[label, f"{r['dt']:.3g}", f"{r['wall']:.0f}"] + [convergence._fmt(r[k], kind) for k, _, kind in COLUMNS]
            for label, r in rs]
    # the paper's one average velocity, read as either speed (docs/validation.md)
    body.append(["paper (PMB)", "8.7e-08", "-", paper["initiation_us"], paper["edge_us"], "-",
                 paper["avg_velocity_mps"], paper["avg_velocity_mps"], "-", "-", "-"])
    base = rs[0][1]
    diffs = []
    for label, r in rs[1:]:
        parts = []
        for k, h, kind in COLUMNS:
            if r[k] is None or base[k] is None:
                continue
            if kind == "v":
                parts.append(f"{h.split(' [')[0]} {100 * (r[k] / base[k] - 1):+.1f} %")
            elif kind == "t":
                parts.append(f"{h.split(' [')[0]} {r[k] - base[k]:+.2f} us")
        diffs.append(f"{label} against PMB: " + ", ".join(parts) + ".")
    return "\n".join(markdown(head, body) + [""] + diffs) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python3 -m pericrack study lps", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--results", default=str(ARCHIVE), help="the LPS runs' folder (default studies/lps)")
    p = sub.add_parser("run", parents=[common], help="run the LPS references not finished (resumable)")
    p.add_argument("--np", dest="np_", type=int, default=2, help="MPI ranks (default 2)")
    p = sub.add_parser("report", parents=[common], help="the comparison table")
    p.add_argument("--page", help="also write it into this page, between its markers")
    p.add_argument("--figure", help="also draw the damage maps at 91.35 us into this PNG")
    a = ap.parse_args(argv)
    if a.cmd == "run":
        run(a.results, a.np_)
        return 0
    publish(table(rows(a.results)), a.page, BEGIN, END, ap.error)
    if a.figure:
        print("wrote", figure(a.figure, a.results) or "no figure: no LPS damage map")
    return 0
